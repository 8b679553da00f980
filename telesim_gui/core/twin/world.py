"""The twin's PyBullet world: the robot from its assembled URDF, the table, cubes and target.

Each TwinWorld owns one PyBullet client (DIRECT, no window). The renderer process builds its own
copy from the same profile and mirrors joint positions and object poses: PyBullet holds the GIL
for every call, so drawing must not share an interpreter with the control loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.twin.bullet import p, quiet
from telesim_gui.core.twin.transforms import quat_about_z, quat_from_rpy

CUBE_COLOURS = ((0.85, 0.15, 0.15, 1), (0.15, 0.65, 0.2, 1), (0.15, 0.35, 0.85, 1), (0.9, 0.75, 0.1, 1))
TABLE_COLOUR = (0.72, 0.58, 0.42, 1)
TARGET_COLOUR = (0.1, 0.8, 0.3, 0.55)
FLOOR_DROP = 0.72  # a typical lab table height, for the floor drawn under it


@dataclass
class TwinState:
    """What the renderer needs to mirror the twin: every movable joint and every object pose."""

    joints: dict[str, float] = field(default_factory=dict)
    objects: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = field(default_factory=dict)


class TwinWorld:
    def __init__(self, profile: RobotProfile, urdf_path: Path, *, decor: bool = False,
                 on_connect: Callable[[int], None] | None = None):
        """`on_connect(cid)` runs before anything is built: the EGL renderer plugin draws only
        the bodies created after it was loaded, so the renderer loads it there."""
        self.profile = profile
        self.cid = p.connect(p.DIRECT)
        if on_connect is not None:
            on_connect(self.cid)
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        base = profile.model.base
        with quiet():  # links without <inertial> make PyBullet print a warning per link
            self.robot = p.loadURDF(
                str(urdf_path),
                basePosition=base.xyz,
                baseOrientation=quat_from_rpy(base.rpy).tolist(),
                useFixedBase=True,
                flags=p.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=self.cid,
            )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {p.getBodyInfo(self.robot, physicsClientId=self.cid)[0].decode(): -1}
        self.movable: list[str] = []
        for i in range(p.getNumJoints(self.robot, physicsClientId=self.cid)):
            info = p.getJointInfo(self.robot, i, physicsClientId=self.cid)
            name, jtype, link = info[1].decode(), info[2], info[12].decode()
            self.joint_index[name] = i
            self.link_index[link] = i
            if jtype != p.JOINT_FIXED:
                self.movable.append(name)
        self._colour_links()
        self.arm_indices = [self.joint_index[n] for n in profile.arm.joint_names]
        self.gripper_indices = [self.joint_index[j.name] for j in profile.gripper.joints]
        self.objects: dict[str, int] = {}
        self._build_table()
        self._build_cubes()
        self._build_target()
        if decor:
            self._build_decor()
        for name, value in profile.model.rest_joints.items():
            p.resetJointState(self.robot, self.joint_index[name], value, physicsClientId=self.cid)
        self.set_arm(profile.arm.home)
        self.set_gripper(profile.gripper.command_min)

    def _colour_links(self) -> None:
        colours = self.profile.model.link_colours
        if not colours:
            return
        names = {index: name for name, index in self.link_index.items()}
        for shape in p.getVisualShapeData(self.robot, physicsClientId=self.cid):
            link, geom = shape[1], shape[2]
            rgba = colours.get(names.get(link, ""), colours.get("*") if geom == p.GEOM_MESH else None)
            if rgba is not None:
                p.changeVisualShape(self.robot, link, rgbaColor=list(rgba), physicsClientId=self.cid)

    # --- scene -----------------------------------------------------------------------------
    def _box(self, name, center, size, colour, *, mass=0.0, collide=True, orientation=(0, 0, 0, 1)):
        half = [s / 2 for s in size]
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=self.cid)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid) if collide else -1
        body = p.createMultiBody(mass, col, vis, list(center), list(orientation), physicsClientId=self.cid)
        self.objects[name] = body
        return body

    def _build_table(self):
        table = self.profile.task.table
        self._box("table", table.center, table.size, TABLE_COLOUR)
        for i, box in enumerate(self.profile.safety.collision_world.obstacles):
            self._box(f"obstacle:{box.name or i}", box.center, box.size, (0.5, 0.5, 0.55, 1),
                      orientation=quat_from_rpy(box.rpy).tolist())

    def _build_cubes(self):
        task = self.profile.task
        s = task.cube_size
        for i, cube in enumerate(task.cubes):
            body = self._box(f"cube:{cube.name}", task.cube_position(cube), (s, s, s),
                             CUBE_COLOURS[i % len(CUBE_COLOURS)], mass=task.cube_mass)
            p.changeDynamics(body, -1, lateralFriction=1.0, physicsClientId=self.cid)

    def _build_target(self):
        task = self.profile.task
        side = task.target_size
        # Drawn 1 mm above the table so it never z-fights; no collision, it is paint on the table.
        center = (task.target.xy[0], task.target.xy[1], task.table.top_z + 0.0005)
        self._box("target", center, (side, side, 0.001), TARGET_COLOUR, collide=False)

    def _build_decor(self):
        table = self.profile.task.table
        cx, cy, _ = table.center
        sx, sy, _ = table.size
        floor_z = table.top_z - FLOOR_DROP
        self._box("decor:floor", (cx, cy, floor_z - 0.005), (max(sx, 2.5) * 2, max(sy, 2.5) * 2, 0.01),
                  (0.86, 0.87, 0.89, 1), collide=False)
        leg_h = FLOOR_DROP - table.size[2]
        for ix in (-1, 1):
            for iy in (-1, 1):
                center = (cx + ix * (sx / 2 - 0.04), cy + iy * (sy / 2 - 0.04), floor_z + leg_h / 2)
                self._box(f"decor:leg{ix}{iy}", center, (0.04, 0.04, leg_h), (0.45, 0.36, 0.27, 1), collide=False)

    def reset_cubes(self) -> None:
        """Put every cube back exactly on its triangle vertex, at rest."""
        task = self.profile.task
        for cube in task.cubes:
            body = self.objects[f"cube:{cube.name}"]
            p.resetBasePositionAndOrientation(body, task.cube_position(cube), quat_about_z(cube.yaw).tolist(),
                                              physicsClientId=self.cid)
            p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.cid)

    # --- robot -----------------------------------------------------------------------------
    def set_arm(self, q) -> None:
        # One batched call: resetJointState per joint costs ~10 µs each, and the 500 Hz loop
        # sets the arm several times a cycle (IK, collision check).
        if len(q) != len(self.arm_indices):
            raise ValueError(f"{len(q)} joint values for {len(self.arm_indices)} arm joints")
        p.resetJointStatesMultiDof(self.robot, self.arm_indices, [[float(v)] for v in q], physicsClientId=self.cid)

    def arm_positions(self) -> np.ndarray:
        states = p.getJointStates(self.robot, self.arm_indices, physicsClientId=self.cid)
        return np.array([s[0] for s in states])

    def set_gripper(self, command: float) -> None:
        """Command in the profile's units (T42: degrees per finger, 0 open … 115 closed)."""
        g = self.profile.gripper
        span = g.command_max - g.command_min
        ratio = min(max((command - g.command_min) / span, 0.0), 1.0)
        if self.gripper_indices:
            values = [[gj.open + ratio * (gj.closed - gj.open)] for gj in g.joints]
            p.resetJointStatesMultiDof(self.robot, self.gripper_indices, values, physicsClientId=self.cid)

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        index = self.link_index[link]
        if index == -1:
            pos, orn = p.getBasePositionAndOrientation(self.robot, physicsClientId=self.cid)
        else:
            state = p.getLinkState(self.robot, index, computeForwardKinematics=True, physicsClientId=self.cid)
            pos, orn = state[4], state[5]
        return np.array(pos), np.array(orn)

    # --- mirroring -------------------------------------------------------------------------
    def state(self) -> TwinState:
        indices = [self.joint_index[n] for n in self.movable]
        states = p.getJointStates(self.robot, indices, physicsClientId=self.cid)
        objects = {}
        for name, body in self.objects.items():
            if name.startswith("cube:"):
                pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
                objects[name] = (tuple(pos), tuple(orn))
        return TwinState({n: s[0] for n, s in zip(self.movable, states, strict=True)}, objects)

    def apply_state(self, state: TwinState) -> None:
        for name, value in state.joints.items():
            index = self.joint_index.get(name)
            if index is not None:
                p.resetJointState(self.robot, index, value, physicsClientId=self.cid)
        for name, (pos, orn) in state.objects.items():
            body = self.objects.get(name)
            if body is not None:
                p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.cid)

    def close(self) -> None:
        if self.cid is not None and p.isConnected(self.cid):
            p.disconnect(self.cid)
        self.cid = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
