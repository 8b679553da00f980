"""Where the autopilot's hand goes to take a cube and set it on the tower, checked with the IK.

The fingers close along one axis of the TCP frame (measured from the open fingers); a grasp
lines that axis up with a face of the cube and points the approach axis down. The study's front
cube is out of reach pointing straight down on purpose, so the approach is tilted outward, about
the closing axis, in steps until the arm reaches it. The same tilt is kept to set the cube down
(the cube must land flat), turned about the vertical by whichever quarter turn works.

A plan is accepted only if the IK can follow it *continuously* from where the arm is, through
every waypoint and the straight moves between them — as the pipeline's tracker will — since a
pose reachable from some seed may sit behind a joint limit from the arm's actual configuration.
The grasp is also raised until the fingertips clear the table by FINGER_CLEARANCE_M: the safety
filter holds any link within 5 mm of the table.

The fingertips pinch `gripper.pinch_depth_m` down the approach from the TCP, so with the approach
tilted the TCP is moved back by that depth's horizontal part: the pinch, not the TCP, comes over
the cube's centre (the T42's fingertips, 43.5 mm down, pinched 7.5 mm beside the centre at 10°
of tilt, and a cube pinched beside its centre is twisted by its weight: grasp_slip.py). The cube
is set down with the same shift, so its centre lands on the tower's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.gripper_geometry import finger_links
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import (
    angle_between,
    quat_about_z,
    quat_from_matrix,
    quat_multiply,
    quat_slerp,
    quat_to_matrix,
)

TILTS_DEG = (0.0, 10.0, 20.0, 30.0, 40.0)
REACH_TOL_M = 0.002
REACH_TOL_RAD = np.radians(2.0)
FINGER_CLEARANCE_M = 0.012
FINGERTIP_MAX_OF_CUBE = 0.6  # fingertips at most this far up the cube's side, or no pinch
OVER_TOWER_M = 0.04  # the held cube comes in this far above where it is let go
PATH_STEP_M = 0.03  # the straight moves are checked every 3 cm
PATH_STEP_RAD = np.radians(6.0)


@dataclass(frozen=True)
class CubePlan:
    waypoints: list[tuple[str, np.ndarray, np.ndarray]]  # (label, TCP position, TCP quaternion)
    tilt_deg: float
    lift_m: float  # how far above the cube's centre the TCP grasps
    end_q: np.ndarray


def closing_axis(kin: ArmKinematics) -> int:
    """Which TCP axis (0 = x, 1 = y) runs from one open finger to the other."""
    world = kin.world
    fingers = list(finger_links(world).values())
    if len(fingers) < 2:
        return 0
    _, tcp_q = kin.tcp_pose(kin.home)
    centres = []
    for links in fingers[:2]:
        states = p.getLinkStates(world.robot, sorted(links), computeForwardKinematics=True, physicsClientId=world.cid)
        centres.append(np.mean([s[0] for s in states], axis=0))
    local = quat_to_matrix(tcp_q).T @ (centres[0] - centres[1])
    return int(np.argmax(np.abs(local[:2])))


def _frame(approach: np.ndarray, closing: np.ndarray, axis: int) -> np.ndarray:
    """TCP rotation whose z is `approach` and whose `axis` column is `closing` (right-handed)."""
    z = approach / np.linalg.norm(approach)
    c = closing - np.dot(closing, z) * z
    c /= np.linalg.norm(c)
    if axis == 1:
        y, x = c, np.cross(c, z)
    else:
        x, y = c, np.cross(z, c)
    return np.column_stack([x, y, z])


class GraspPlanner:
    def __init__(self, kin: ArmKinematics, base_xy=(0.0, 0.0), collision=None):
        """`collision`: a CollisionModel on the same world; with it, a path the safety filter
        would hold (a link on the table, Baxter's elbow on its head) is refused in planning."""
        self.kin, self.collision = kin, collision
        self.axis = closing_axis(kin)
        self.base_xy = np.asarray(base_xy, float)
        self.fingers = sorted(set().union(*finger_links(kin.world).values())) if kin.world.profile.gripper.joints else []
        self.pinch_depth = float(kin.world.profile.gripper.pinch_depth_m)

    # --- orientations -----------------------------------------------------------------------------
    def candidates(self, position, yaw: float, tilt_deg: float, near) -> list[np.ndarray]:
        """Grasp orientations for a cube at `position` with `yaw`, nearest `near` first."""
        radial = np.array([*(np.asarray(position[:2]) - self.base_xy), 0.0])
        radial /= max(np.linalg.norm(radial), 1e-9)
        out = []
        for quarter in range(4):
            face = quat_to_matrix(quat_about_z(yaw + quarter * np.pi / 2))[:, 0]
            # Tilting about the closing axis leans the approach along the cube's other face axis;
            # lean it away from the base, where the reach runs out.
            lean = np.cross(np.array([0.0, 0.0, 1.0]), face)
            if np.dot(lean, radial) < 0:
                lean = -lean
            t = np.radians(tilt_deg)
            approach = np.array([0.0, 0.0, -np.cos(t)]) + np.sin(t) * lean
            out.append(quat_from_matrix(_frame(approach, face, self.axis)))
        return sorted(out, key=lambda q: angle_between(q, near))

    def reach_tilt(self, position, yaw: float) -> float:
        """The least of TILTS_DEG at which the IK reaches a grasp of the cube at `position` from
        home (the pinch centred as plan() centres it); the last if none does. A cheap stand-in
        for a full plan: IK solves only, no path."""
        position = np.asarray(position, float)
        for tilt in TILTS_DEG:
            for q in self.candidates(position, yaw, tilt, np.array([0.0, 0.0, 0.0, 1.0])):
                if self._solve(position + self.pinch_shift(q), q, self.kin.home) is not None:
                    return tilt
        return TILTS_DEG[-1]

    # --- following a path ----------------------------------------------------------------------------
    def _solve(self, position, orientation, seed) -> np.ndarray | None:
        res = self.kin.solve(position, orientation, seed=seed, iterations=60)
        if res.position_error < REACH_TOL_M and res.angle_error < REACH_TOL_RAD:
            return res.q
        return None

    def pinch_shift(self, orientation) -> np.ndarray:
        """Where the TCP goes relative to the point to pinch, horizontally, so that the fingertips
        (on the TCP's centre line, pinch_depth down its approach) come over it."""
        approach = quat_to_matrix(orientation)[:, 2]
        return -self.pinch_depth * np.array([approach[0], approach[1], 0.0])

    def _follow(self, q, start, goal) -> np.ndarray | None:
        """q after tracking the straight move start → goal (None if the IK loses it)."""
        (p0, q0), (p1, q1) = start, goal
        n = int(max(np.linalg.norm(p1 - p0) / PATH_STEP_M, angle_between(q0, q1) / PATH_STEP_RAD, 1))
        for i in range(1, n + 1):
            s = i / n
            q = self._solve(p0 + s * (p1 - p0), quat_slerp(q0, q1, s), q)
            if q is None or (self.collision is not None and not self.collision.check(q).safe):
                return None
        return q

    def _fingertip_gap(self, q) -> float:
        """Lowest fingertip above the table top at q (m)."""
        self.kin.world.set_arm(q)
        if not self.fingers:
            return np.inf
        lows = [p.getAABB(self.kin.world.robot, link, physicsClientId=self.kin.cid)[0][2] for link in self.fingers]
        return float(min(lows) - self.kin.world.profile.task.table.top_z)

    # --- a cube -------------------------------------------------------------------------------------
    def plan(self, q_now, cube_position, yaw: float, place_centre, clearance: float) -> CubePlan | None:
        """Take the cube at `cube_position` and set it with its centre at `place_centre`."""
        q_now = np.asarray(q_now, float)
        start = self.kin.tcp_pose(q_now)
        cube = np.asarray(cube_position, float)
        place_centre = np.asarray(place_centre, float)
        for tilt in TILTS_DEG:
            for grasp_q in self.candidates(cube, yaw, tilt, start[1]):
                plan = self._try(q_now, start, cube, grasp_q, place_centre, clearance, tilt)
                if plan is not None:
                    return plan
        return None

    def _try(self, q, start, cube, grasp_q, place_centre, clearance, tilt) -> CubePlan | None:
        at = cube + self.pinch_shift(grasp_q)
        q_grasp = self._solve(at, grasp_q, q)
        if q_grasp is None:
            return None
        gap = self._fingertip_gap(q_grasp)
        lift = max(0.0, FINGER_CLEARANCE_M - gap)
        if gap + lift > FINGERTIP_MAX_OF_CUBE * self.kin.world.profile.task.cube_size:
            return None  # fingers that clear the table would only brush the cube's top
        up = np.array([0.0, 0.0, 1.0])
        grasp = (at + lift * up, grasp_q)
        above = (grasp[0] + clearance * up, grasp_q)
        for turn in sorted((quat_multiply(quat_about_z(k * np.pi / 2), grasp_q) for k in range(4)),
                           key=lambda t: angle_between(t, grasp_q)):
            place = (place_centre + self.pinch_shift(turn) + lift * up, turn)
            over = (place[0] + OVER_TOWER_M * up, turn)
            # Carried at the height it will be set down from, at least: the straight move to the
            # tower must pass over the cubes already on it, not through the top one.
            lifted = (np.array([*grasp[0][:2], max(above[0][2], over[0][2])]), grasp_q)
            path = [("above cube", *above), ("grasp", *grasp), ("lift", *lifted), ("over tower", *over),
                    ("release", *place), ("retreat", *over)]
            qq, prev = q, start
            if self.collision is not None:
                self.collision.invalidate()  # each try starts again from the arm as it is
            for _, position, orientation in path:
                qq = self._follow(qq, prev, (position, orientation))
                if qq is None:
                    break
                prev = (position, orientation)
            if qq is not None:
                return CubePlan(path, tilt, lift, qq)
        return None
