"""The task's scene in one PyBullet client: table, obstacles, cubes, target square, decor.

Built the same way in the twin (for drawing and checks) and in the task's physics (where the
cubes fall and stack), so the two always agree on where everything is.
"""

from __future__ import annotations

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.transforms import quat_about_z, quat_from_rpy

CUBE_COLOURS = ((0.85, 0.15, 0.15, 1), (0.15, 0.65, 0.2, 1), (0.15, 0.35, 0.85, 1), (0.9, 0.75, 0.1, 1))
TABLE_COLOUR = (0.72, 0.58, 0.42, 1)
TARGET_COLOUR = (0.1, 0.8, 0.3, 0.55)
FLOOR_DROP = 0.72  # a typical lab table height, for the floor drawn under it
CUBE_FRICTION = 1.0


class TaskScene:
    def __init__(self, cid: int, profile: RobotProfile, *, decor: bool = False):
        self.cid, self.profile = cid, profile
        self.objects: dict[str, int] = {}
        self._build_table()
        self._build_cubes()
        self._build_target()
        if decor:
            self._build_decor()

    def box(self, name, center, size, colour, *, mass=0.0, collide=True, orientation=(0, 0, 0, 1)):
        half = [s / 2 for s in size]
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=self.cid)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid) if collide else -1
        body = p.createMultiBody(mass, col, vis, list(center), list(orientation), physicsClientId=self.cid)
        self.objects[name] = body
        return body

    def _build_table(self):
        table = self.profile.task.table
        self.box("table", table.center, table.size, TABLE_COLOUR)
        for i, box in enumerate(self.profile.safety.collision_world.obstacles):
            self.box(f"obstacle:{box.name or i}", box.center, box.size, (0.5, 0.5, 0.55, 1),
                     orientation=quat_from_rpy(box.rpy).tolist())

    def _build_cubes(self):
        task = self.profile.task
        s = task.cube_size
        for i, cube in enumerate(task.cubes):
            body = self.box(f"cube:{cube.name}", task.cube_position(cube), (s, s, s),
                            CUBE_COLOURS[i % len(CUBE_COLOURS)], mass=task.cube_mass,
                            orientation=quat_about_z(cube.yaw).tolist())
            p.changeDynamics(body, -1, lateralFriction=CUBE_FRICTION, physicsClientId=self.cid)

    def _build_target(self):
        task = self.profile.task
        side = task.target_size
        # Drawn 1 mm above the table so it never z-fights; no collision, it is paint on the table.
        center = (task.target.xy[0], task.target.xy[1], task.table.top_z + 0.0005)
        self.box("target", center, (side, side, 0.001), TARGET_COLOUR, collide=False)

    def _build_decor(self):
        table = self.profile.task.table
        cx, cy, _ = table.center
        sx, sy, _ = table.size
        floor_z = table.top_z - FLOOR_DROP
        self.box("decor:floor", (cx, cy, floor_z - 0.005), (max(sx, 2.5) * 2, max(sy, 2.5) * 2, 0.01),
                 (0.86, 0.87, 0.89, 1), collide=False)
        leg_h = FLOOR_DROP - table.size[2]
        for ix in (-1, 1):
            for iy in (-1, 1):
                center = (cx + ix * (sx / 2 - 0.04), cy + iy * (sy / 2 - 0.04), floor_z + leg_h / 2)
                self.box(f"decor:leg{ix}{iy}", center, (0.04, 0.04, leg_h), (0.45, 0.36, 0.27, 1), collide=False)

    def cube_bodies(self) -> dict[str, int]:
        """Cube name (as in the profile) → body."""
        return {name[5:]: body for name, body in self.objects.items() if name.startswith("cube:")}

    def reset_cubes(self) -> None:
        """Put every cube back exactly on its triangle vertex, at rest."""
        task = self.profile.task
        for cube in task.cubes:
            body = self.objects[f"cube:{cube.name}"]
            p.resetBasePositionAndOrientation(body, task.cube_position(cube), quat_about_z(cube.yaw).tolist(),
                                              physicsClientId=self.cid)
            p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.cid)
