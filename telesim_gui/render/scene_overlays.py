"""The overlays as bodies in the renderer's world (runs in the renderer process only).

PyBullet's getCameraImage draws no debug lines, so lines are thin boxes. Everything here is
built after the renderer chose its backend, because the EGL plugin leaves out bodies created
before it was loaded. Bodies are repositioned only when a value changed: the renderer applies
every message it gets, and most of them repeat the previous markers.

With EGL a safety plane is a translucent sheet with a border; TinyRenderer draws every alpha
as opaque, so there a plane is a grid of bars that hides nothing behind it.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.transforms import quat_from_matrix
from telesim_gui.render.ghost_robot import GhostRobot
from telesim_gui.render.overlays import Markers, Overlays, PlaneOverlay
from telesim_gui.render.visual_body import Part, VisualBody, bar

PLANE_ENABLED = ((0.95, 0.25, 0.2, 0.18), (0.9, 0.2, 0.15, 1.0))  # sheet, bars
PLANE_DISABLED = ((0.6, 0.62, 0.66, 0.10), (0.55, 0.57, 0.6, 1.0))
WORKSPACE_RGBA = (0.95, 0.7, 0.1, 1.0)
AXIS_RGBA = ((0.9, 0.15, 0.15, 1.0), (0.15, 0.75, 0.2, 1.0), (0.2, 0.35, 0.95, 1.0))
TARGET_RGBA = (1.0, 0.55, 0.1, 0.45)
TCP_RGBA = (0.1, 0.85, 0.95, 1.0)
BAR = 0.004  # m, thick enough to stay a pixel wide across the table at 640x480
GRID = 2  # cells per side of a plane drawn without translucency: border and a centre cross


def plane_patch(plane: PlaneOverlay, lo, hi) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(centre, rotation whose z is the normal, half width, half height) of the part of the
    plane that covers the workspace box: a patch bounding the box's corners projected onto it."""
    n = np.asarray(plane.normal, float)
    u = np.cross(n, np.eye(3)[int(np.argmin(np.abs(n)))])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T
    rel = corners - np.asarray(plane.point, float)
    cu, cv = rel @ u, rel @ v
    centre = np.asarray(plane.point, float) + u * (cu.max() + cu.min()) / 2 + v * (cv.max() + cv.min()) / 2
    return centre, np.column_stack([u, v, n]), (cu.max() - cu.min()) / 2, (cv.max() - cv.min()) / 2


def _plane_parts(hu: float, hv: float, translucent: bool, colours) -> list[Part]:
    sheet, bar_rgba = colours
    parts = [Part("box", (hu, hv, 0.001), sheet)] if translucent else []
    steps = [-1.0, 1.0] if translucent else list(np.linspace(-1.0, 1.0, GRID + 1))
    for s in steps:
        parts += bar((-hu, s * hv, 0), (hu, s * hv, 0), BAR, bar_rgba)
        parts += bar((s * hu, -hv, 0), (s * hu, hv, 0), BAR, bar_rgba)
    return parts


def _box_edges(lo, hi) -> list[Part]:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    parts = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        for i in (0, 1):
            for j in (0, 1):
                a = lo.copy()
                a[others[0]] = (lo, hi)[i][others[0]]
                a[others[1]] = (lo, hi)[j][others[1]]
                b = a.copy()
                b[axis] = hi[axis]
                parts += bar(a, b, BAR, WORKSPACE_RGBA)
    return parts


def _frame_marker(radius: float, rgba, axis_length: float, axis_bar: float) -> list[Part]:
    """A sphere at the origin with x, y, z bars: shows a pose's position and its orientation."""
    parts = [Part("sphere", (radius,), rgba)]
    for axis, colour in enumerate(AXIS_RGBA):
        tip = np.zeros(3)
        tip[axis] = axis_length
        parts += bar((0, 0, 0), tip, axis_bar, colour)
    return parts


class SceneOverlays:
    def __init__(self, world, urdf_path, translucent: bool):
        self.world = world
        self.safety = world.profile.safety
        self.translucent = translucent
        cid = world.cid
        self.target = VisualBody(cid, _frame_marker(0.02, TARGET_RGBA, 0.08, 0.006))
        self.tcp = VisualBody(cid, _frame_marker(0.008, TCP_RGBA, 0.04, 0.003))
        self.ghost = GhostRobot(world, urdf_path, translucent)
        # Keyed by geometry; a body is never removed (see visual_body.py), only hidden.
        self.planes: dict[tuple, tuple[VisualBody, tuple]] = {}
        self.boxes: dict[tuple, VisualBody] = {}
        self.overlays = Overlays()
        self.markers = Markers()
        self.set_overlays(Overlays())

    def set_overlays(self, overlays: Overlays) -> None:
        overlays = overlays.resolved(self.safety)
        lo, hi = overlays.workspace
        shown: set[int] = set()
        if overlays.show_planes:
            for plane in overlays.planes:
                body, pose = self._plane(plane, lo, hi)
                body.recolour(self._plane_colours(plane, len(body.colours)))
                body.place(*pose)
                shown.add(id(body))
        if overlays.show_workspace:
            if (lo, hi) not in self.boxes:
                self.boxes[(lo, hi)] = VisualBody(self.world.cid, _box_edges(lo, hi))
            box = self.boxes[(lo, hi)]
            box.place((0, 0, 0))
            shown.add(id(box))
        for body in [b for b, _ in self.planes.values()] + list(self.boxes.values()):
            if id(body) not in shown:
                body.hide()
        self.overlays = overlays
        self._apply_markers()

    def _plane(self, plane: PlaneOverlay, lo, hi) -> tuple[VisualBody, tuple]:
        key = (plane.point, plane.normal, lo, hi)
        if key not in self.planes:
            centre, rot, hu, hv = plane_patch(plane, lo, hi)
            # Enabled colours at first; recoloured at once if the plane is disabled.
            parts = _plane_parts(hu, hv, self.translucent, PLANE_ENABLED)
            self.planes[key] = (VisualBody(self.world.cid, parts), (centre, quat_from_matrix(rot)))
        return self.planes[key]

    def _plane_colours(self, plane: PlaneOverlay, count: int) -> list:
        sheet, bar = PLANE_ENABLED if plane.enabled else PLANE_DISABLED
        return ([sheet] if self.translucent else [bar]) + [bar] * (count - 1)

    def set_markers(self, markers: Markers) -> None:
        self.markers = markers
        self._apply_markers()

    def _apply_markers(self) -> None:
        o, m = self.overlays, self.markers
        for body, shown, pose in ((self.target, o.show_target, m.target_pose), (self.tcp, o.show_tcp, m.tcp_pose)):
            if shown and pose is not None:
                body.place(*pose)
            else:
                body.hide()
        if o.show_real_robot and m.real_joints:
            self.ghost.show(m.real_joints)
        else:
            self.ghost.hide()
