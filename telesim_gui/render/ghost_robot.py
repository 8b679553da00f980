"""The real robot's ghost: a second, see-through copy of the arm posed by the joints it reports.

It shows how far the real arm lags or strays from the twin. Loaded the first time joints arrive
(UR3 0.3 s, Baxter 1.5 s), so a session without a real robot never pays for a second arm in
every frame. TinyRenderer draws no translucency: there the ghost is a solid blue arm.

The EGL plugin keeps one graphics shape per mesh file name, and a shape with any see-through
instance is drawn in its transparent pass for every body using it: a translucent ghost loaded
from the twin's own URDF makes the twin's arm render wrongly (caps drawn white). So with EGL
the ghost loads a copy of the URDF whose meshes are reached through symlinks of its own.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from telesim_gui.core import paths
from telesim_gui.core.twin.bullet import p, quiet
from telesim_gui.core.twin.transforms import quat_from_rpy
from telesim_gui.render.visual_body import FAR_AWAY, IDENTITY

GHOST_RGB = (0.35, 0.65, 1.0)
GHOST_ALPHA = 0.35


def unshared_copy(urdf_path) -> Path:
    """A copy of the URDF whose mesh files have names no other body uses (symlinks, cached).

    Falls back to the original where symlinks cannot be made (Windows without developer
    mode; it has no EGL plugin, so nothing shares shapes there anyway).
    """
    urdf_path = Path(urdf_path)
    stamp = f"{urdf_path.resolve()}:{urdf_path.stat().st_mtime_ns}".encode()
    folder = paths.user_cache_dir() / "ghost" / hashlib.sha1(stamp).hexdigest()[:16]
    copy = folder / urdf_path.name
    if copy.exists():
        return copy
    folder.mkdir(parents=True, exist_ok=True)
    links: dict[Path, Path] = {}

    def relink(match: re.Match) -> str:
        source = Path(match.group(1))
        source = source if source.is_absolute() else urdf_path.parent / source
        if source not in links:
            links[source] = folder / f"{len(links)}_{source.name}"
            if not links[source].exists():
                os.symlink(source, links[source])
        return f'filename="{links[source]}"'

    try:
        text = re.sub(r'filename="([^"]+)"', relink, urdf_path.read_text())
    except OSError:
        return urdf_path
    partial = copy.with_suffix(".partial")
    partial.write_text(text)
    partial.replace(copy)  # a crash mid-write never leaves a half URDF to be found next time
    return copy


class GhostRobot:
    def __init__(self, world, urdf_path, translucent: bool):
        self.world = world
        self.urdf_path = urdf_path
        self.translucent = translucent
        self.alpha = GHOST_ALPHA if translucent else 1.0
        self.body: int | None = None
        self.links: list[int] = []
        self.visible = False
        self.joints: dict[str, float] = {}

    @property
    def loaded(self) -> bool:
        return self.body is not None

    def _load(self) -> None:
        cid = self.world.cid
        base = self.world.profile.model.base
        source = unshared_copy(self.urdf_path) if self.translucent else self.urdf_path
        with quiet():  # the same inertia warnings the twin's own load printed
            self.body = p.loadURDF(str(source), basePosition=list(FAR_AWAY), useFixedBase=True,
                                   physicsClientId=cid)
        self.base_pose = (list(base.xyz), quat_from_rpy(base.rpy).tolist())
        self.links = list(range(-1, p.getNumJoints(self.body, physicsClientId=cid)))
        for link in self.links:  # it must never take part in a contact or distance query
            p.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=cid)
        self._set_alpha(0.0)

    def _set_alpha(self, alpha: float) -> None:
        for link in self.links:
            p.changeVisualShape(self.body, link, rgbaColor=[*GHOST_RGB, alpha], physicsClientId=self.world.cid)

    def show(self, joints: dict[str, float]) -> None:
        if self.body is None:
            self._load()
        cid = self.world.cid
        if not self.visible:
            p.resetBasePositionAndOrientation(self.body, *self.base_pose, physicsClientId=cid)
            self._set_alpha(self.alpha)
            self.visible = True
        if joints == self.joints:
            return
        # The same URDF, so the twin's joint indices are the ghost's too.
        named = [(self.world.joint_index[n], v) for n, v in joints.items() if n in self.world.joint_index]
        if named:
            p.resetJointStatesMultiDof(self.body, [i for i, _ in named], [[float(v)] for _, v in named],
                                       physicsClientId=cid)
        self.joints = dict(joints)

    def hide(self) -> None:
        if not self.visible:
            return
        self._set_alpha(0.0)
        p.resetBasePositionAndOrientation(self.body, list(FAR_AWAY), list(IDENTITY), physicsClientId=self.world.cid)
        self.visible = False
