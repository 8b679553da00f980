"""Where the twin would put the TCP in the task: a cube's grasp pose, the tower's place pose.

Read from the task twin as the operator sees it: the cubes where they are now, the tower as the
detector counts it, the held cube where the hand carries it. Called on the thread that steps the
task (the pipeline's), which is the only one that moves it.

- A cube's **grasp pose** (blend's goals): the TCP over the cube's centre raised by the grasp's
  lift (how far above the centre the fingertips clear the table, taken from one plan of the
  grasp planner when the targets are built), its closing axis on one pair of the cube's faces:
  the quarter turn nearest `near` (GraspPlanner.candidates). It points down, tilted outwards as
  the planner tilts it for a cube out of reach pointing down (the cube's tilt from its place in
  the layout, worked out when the targets are built: `grasp_tilts`), the TCP moved back so that
  the pinch comes over the centre (GraspPlanner.pinch_shift). The four are worked out again only
  when the cube has moved (they cost ~1 ms a cube, the loop's cycle is 2 ms). The assisted_grasp
  mode plans each approach in full instead (assisted_grasp.py).
- The tower's **place pose** for the cube in the hand: the TCP pose that sets that cube, held as
  it is held now, flat on the tower's top cube (or on the target square), its faces square with
  the cube below, `PLACE_GAP_M` above its resting place. Worked out from the hold itself (the
  cube's pose in the TCP frame), so a cube taken off-centre or turned still lands square.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.task.grasp_plan import GraspPlanner
from telesim_gui.core.task.task_twin import TaskTwin
from telesim_gui.core.twin.transforms import angle_between, quat_from_matrix, quat_to_matrix

TOWER = "tower"  # the goal that is the tower's top
PLACE_GAP_M = 0.004  # the held cube is let go this far above its resting place (as the autopilot does)
UP = np.array([0.0, 0.0, 1.0])
TABLE_CLEAR_OF_CUBE = 0.4  # of a cube's side: the fingertips this far above the bare table are clear of it
MOVED_M, TURNED_RAD = 0.001, np.radians(0.5)  # a cube moved less is where its grasps were worked out

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Goal:
    name: str  # a cube's name, or TOWER
    point: np.ndarray  # what the hand heads for: a cube's centre, or where the held cube's centre goes
    pose: Pose  # the TCP pose that grasps it, or sets the held cube there


def yaw_of(orientation) -> float:
    m = quat_to_matrix(np.asarray(orientation, float))
    return float(np.arctan2(m[1, 0], m[0, 0]))


def _about(axis, angle: float) -> np.ndarray:
    """The rotation matrix of `angle` about the unit `axis` (Rodrigues)."""
    k = np.asarray(axis, float)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def set_flat(cube_rotation: np.ndarray, yaw_ref: float) -> np.ndarray:
    """The cube's rotation turned the least so that a face lies flat and its sides are square
    with `yaw_ref` (any quarter turn of it: a cube is the same every 90°)."""
    k = int(np.argmax(np.abs(cube_rotation[2, :])))  # the face normal nearest vertical
    normal = cube_rotation[:, k] * np.sign(cube_rotation[2, k])
    axis = np.cross(normal, UP)
    s = np.linalg.norm(axis)
    tilt = _about(axis / s, float(np.arctan2(s, normal @ UP))) if s > 1e-12 else np.eye(3)
    flat = tilt @ cube_rotation
    side = flat[:, (k + 1) % 3]  # a horizontal face normal now
    turn = (yaw_ref - np.arctan2(side[1], side[0]) + np.pi / 4) % (np.pi / 2) - np.pi / 4
    return _about(UP, turn) @ flat


class TaskTargets:
    def __init__(self, task: TaskTwin, planner: GraspPlanner, lift_m: float, tilts: dict[str, float] | None = None):
        """`tilts`: each cube's grasp tilt (deg) by name; a cube not named is grasped untilted."""
        self.task, self.planner, self.lift_m = task, planner, float(lift_m)
        self.tilts = dict(tilts or {})
        layout = task.physics.profile.task
        self.size, self.table_z = layout.cube_size, layout.table.top_z
        self.target_xy = np.array(layout.target.xy, float)
        self._turns: dict[tuple, tuple[np.ndarray, float, list[np.ndarray]]] = {}  # cube → where, yaw, grasps

    # --- what is where ----------------------------------------------------------------------------
    def held(self) -> str | None:
        return self.task.held

    def cube(self, name: str) -> Pose:
        position, orientation = self.task.cube_pose(name)
        return np.asarray(position, float), np.asarray(orientation, float)

    def free_cubes(self) -> dict[str, Pose]:
        """The cubes the hand could take: not held, not standing in the tower."""
        busy = {*self.task.detector.tower, self.task.held}
        return {key.removeprefix("cube:"): (np.asarray(p, float), np.asarray(q, float))
                for key, (p, q) in self.task.cube_poses().items() if key.removeprefix("cube:") not in busy}

    def place_centre(self) -> tuple[np.ndarray, float]:
        """Where the next cube's centre rests (on the tower's top cube, or on the target square),
        and the yaw its sides should be square with."""
        tower = self.task.detector.tower
        if tower:
            top, orientation = self.cube(tower[-1])
            return top + (self.size + PLACE_GAP_M) * UP, yaw_of(orientation)
        return np.array([*self.target_xy, self.table_z + self.size / 2 + PLACE_GAP_M]), 0.0

    def clear_height(self, xy, approach_m: float, goal: str = "") -> float:
        """How high the TCP must be at `xy` for the hand (and a cube it holds) to move sideways
        clear of what is under it: `approach_m` above the grasp height (centre + `lift_m`) of the
        highest cube standing within a cube's side of it (the tower's top, a cube just set
        down), where the fingers would knock it; over the bare table, TABLE_CLEAR_OF_CUBE of a
        side above a table cube's grasp height, where the fingertips only need to clear the table.
        The cube named `goal` is no obstacle: lining the hand up over it is the point."""
        xy, size = np.asarray(xy, float)[:2], self.size
        clear = self.table_z + size / 2 + self.lift_m + TABLE_CLEAR_OF_CUBE * size
        for key, (position, _) in self.task.cube_poses().items():
            if key.removeprefix("cube:") not in (self.held(), goal) and np.linalg.norm(np.asarray(position[:2]) - xy) < size:
                clear = max(clear, float(position[2]) + self.lift_m + approach_m)
        return clear

    # --- poses ------------------------------------------------------------------------------------
    def grasp_pose(self, name: str, near) -> Pose:
        position, orientation = self.cube(name)
        return self.grasp_pose_of(position, orientation, near, name)

    def grasp_pose_of(self, position, orientation, near, name: str = "") -> Pose:
        position, yaw = np.asarray(position, float), yaw_of(orientation)
        known = self._turns.get(name)
        if (known is None or np.linalg.norm(known[0] - position) > MOVED_M
                or abs((yaw - known[1] + np.pi) % (2 * np.pi) - np.pi) > TURNED_RAD):
            tilt = self.tilts.get(name, 0.0)
            known = (position, yaw, self.planner.candidates(position, yaw, tilt, np.array([0.0, 0.0, 0.0, 1.0])))
            if name:
                self._turns[name] = known
        near = np.asarray(near, float)
        best = min(known[2], key=lambda q: angle_between(q, near))
        return position + self.planner.pinch_shift(best) + self.lift_m * UP, best

    def place_pose(self, tcp: Pose) -> Pose | None:
        """The TCP pose that sets the held cube on the tower as it is held now (None: no cube held)."""
        held = self.held()
        if held is None:
            return None
        (cube_p, cube_q), (tcp_p, tcp_q) = self.cube(held), tcp
        r_tcp, r_cube = quat_to_matrix(tcp_q), quat_to_matrix(cube_q)
        in_hand = r_tcp.T @ (cube_p - tcp_p)  # the cube's centre in the TCP frame
        centre, yaw_ref = self.place_centre()
        r_settled = set_flat(r_cube, yaw_ref)
        # The hand turns as the cube must: R_tcp' = R_cube' · (R_tcp⁻¹ · R_cube)⁻¹.
        r_new = r_settled @ r_cube.T @ r_tcp
        return centre - r_new @ in_hand, quat_from_matrix(r_new)

    def goals(self, near, keep: tuple[str, np.ndarray] | None = None) -> dict[str, Goal]:
        """The blend's candidates: each free cube's grasp while the hand is empty, the tower's
        place while it holds a cube (taking another is then no goal, nor placing with nothing).
        Grasps turn the quarter nearest `near`; `keep` (name, orientation): that goal's nearest
        that orientation instead, so a goal being blended towards never flips a quarter turn."""
        if self.held() is not None:
            centre, _ = self.place_centre()
            return {TOWER: Goal(TOWER, centre, self.place_pose(self.task.tcp_pose()))}
        goals = {}
        for name, (position, orientation) in self.free_cubes().items():
            reference = keep[1] if keep is not None and keep[0] == name else near
            goals[name] = Goal(name, position, self.grasp_pose_of(position, orientation, reference, name))
        return goals



def grasp_tilts(planner: GraspPlanner, layout) -> dict[str, float]:
    """Each layout cube's grasp tilt (deg) where it starts: the least the IK reaches it with."""
    return {cube.name: planner.reach_tilt(layout.cube_position(cube), cube.yaw) for cube in layout.cubes}


def grasp_lift(planner: GraspPlanner, layout) -> float:
    """How far above a cube's centre the TCP grasps (the fingertips then clear the table), from
    one plan of the layout's first cube that plans from home; 0 if none does."""
    place = np.array([*layout.target.xy, layout.table.top_z + layout.cube_size / 2 + PLACE_GAP_M])
    for cube in layout.cubes:
        plan = planner.plan(planner.kin.home, layout.cube_position(cube), cube.yaw, place, 0.05)
        if plan is not None:
            return plan.lift_m
    return 0.0
