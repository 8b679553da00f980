"""A body made only to be seen: boxes and spheres fixed together, no collision, no mass.

The renderer's overlays are built from these. Two renderer traits shape the class:
- the EGL plugin keeps a removed body's shapes and hands them to the next body that reuses its
  id, so these bodies are never removed: they are hidden and kept;
- TinyRenderer skips shapes whose alpha is 0 (and draws any other alpha as opaque), while EGL
  still transforms a transparent shape but culls one outside the view. Hiding does both, so a
  hidden overlay costs nothing in either renderer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.transforms import quat_from_matrix

FAR_AWAY = (0.0, 0.0, -1000.0)  # beyond every preset's far plane
IDENTITY = (0.0, 0.0, 0.0, 1.0)
# TinyRenderer tests every pixel of a triangle's screen bounding box, so one long bar seen at
# an angle costs as much as several full-screen fills (the workspace box: +60 ms at 640x480).
# Bars are cut into pieces no longer than this; EGL draws either at the same speed.
BAR_PIECE = 0.1  # m


@dataclass(frozen=True)
class Part:
    shape: str  # "box" (size: half extents) or "sphere" (size: (radius,))
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # in the body's frame
    quat: tuple[float, float, float, float] = IDENTITY


def bar(a, b, thickness: float, rgba) -> list[Part]:
    """A bar of square section from point a to point b (in the body's frame), in short pieces."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    pieces = max(1, int(np.ceil(np.linalg.norm(b - a) / BAR_PIECE)))
    ends = [a + (b - a) * k / pieces for k in range(pieces + 1)]
    return [box_between(ends[k], ends[k + 1], thickness, rgba) for k in range(pieces)]


def box_between(a, b, thickness: float, rgba) -> Part:
    """One box of square section from point a to point b (both in the body's frame)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    x = axis / length
    helper = np.eye(3)[int(np.argmin(np.abs(x)))]
    y = np.cross(x, helper)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    quat = quat_from_matrix(np.column_stack([x, y, z]))
    half = thickness / 2
    return Part("box", (length / 2 + half, half, half), tuple(rgba), tuple((a + b) / 2), tuple(quat))


class VisualBody:
    def __init__(self, cid: int, parts: list[Part]):
        if not parts:
            raise ValueError("a visual body needs at least one part")
        self.cid = cid
        self.colours = [part.rgba for part in parts]
        shapes = [self._shape(part) for part in parts]
        n = len(parts) - 1
        # The first part is the base; the others hang off it on fixed joints at the body's
        # origin, each shape placed by its own visual frame (one colour per link).
        self.body = p.createMultiBody(
            0, -1, shapes[0], list(FAR_AWAY), list(IDENTITY),
            linkMasses=[0] * n, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=shapes[1:],
            linkPositions=[[0, 0, 0]] * n, linkOrientations=[[0, 0, 0, 1]] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n, linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n,
            physicsClientId=cid)
        self.visible = False
        self.pose: tuple | None = None
        self._set_alpha(hidden=True)

    def _shape(self, part: Part) -> int:
        common = {"rgbaColor": list(part.rgba), "visualFramePosition": list(part.xyz),
                  "visualFrameOrientation": list(part.quat), "physicsClientId": self.cid}
        if part.shape == "box":
            return p.createVisualShape(p.GEOM_BOX, halfExtents=list(part.size), **common)
        if part.shape == "sphere":
            return p.createVisualShape(p.GEOM_SPHERE, radius=part.size[0], **common)
        raise ValueError(f"unknown part shape {part.shape!r}")

    def _set_alpha(self, hidden: bool) -> None:
        for link, rgba in enumerate(self.colours, start=-1):
            colour = list(rgba[:3]) + [0.0 if hidden else rgba[3]]
            p.changeVisualShape(self.body, link, rgbaColor=colour, physicsClientId=self.cid)

    def place(self, xyz, quat=IDENTITY) -> None:
        """Show the body with its frame at this pose (no PyBullet call if nothing changed)."""
        pose = (tuple(float(v) for v in xyz), tuple(float(v) for v in quat))
        if not self.visible:
            self._set_alpha(hidden=False)
            self.visible = True
        elif pose == self.pose:
            return
        self.pose = pose
        p.resetBasePositionAndOrientation(self.body, pose[0], pose[1], physicsClientId=self.cid)

    def hide(self) -> None:
        if not self.visible:
            return
        self._set_alpha(hidden=True)
        p.resetBasePositionAndOrientation(self.body, list(FAR_AWAY), list(IDENTITY), physicsClientId=self.cid)
        self.visible = False
        self.pose = None

    def recolour(self, colours: list[tuple[float, float, float, float]]) -> None:
        if len(colours) != len(self.colours):
            raise ValueError(f"{len(colours)} colours for {len(self.colours)} parts")
        if list(colours) == self.colours:
            return
        self.colours = list(colours)
        if self.visible:
            self._set_alpha(hidden=False)
