"""The twin's final approach, planned and then played as a TCP target on the operator's clock.

Planned off the loop (a plan takes the grasp planner 0.07–0.35 s on the UR3, measured: fourteen
to seventy of the pipeline's cycles) on a twin world of the assistant's own, by `Planning`: a
worker thread live, at once in a simulated run (deterministic). Two plans:

- **grasp** (GraspPlanner.plan, whose path the IK follows continuously from the arm's joints,
  collision-checked): above the cube by `approach_m`, lined up with its faces → down to the grasp
  → grip closed → lifted to the plan's carrying height;
- **place**: over the tower's top by `approach_m`, turned so the held cube lands square → down
  to the release → grip opened → back up; both poses checked with the IK from the arm's joints.

`Approach` plays the steps from wherever the TCP target is when it starts (so its first target
is the last one; the line-up move is left out when the straight line down from there passes
through the line-up's own arrival tolerance: `straight_in`), each move a minimum-jerk path at
the settings' speeds, ending when the TCP has arrived (within 7 mm and 3°, the autopilot's
tolerance), or failing once the TCP has come no closer (by PROGRESS_M) for `PATIENCE_S`: held
by the safety filter or a limit, not merely slow (a loaded machine or a slow arm still gets
there).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from telesim_gui.core.task.assist.targets import UP, yaw_of
from telesim_gui.core.task.grasp_plan import REACH_TOL_M, REACH_TOL_RAD, GraspPlanner
from telesim_gui.core.twin.transforms import angle_between, quat_slerp

ARRIVED_M = 0.007
ARRIVED_RAD = np.radians(3.0)
PATIENCE_S = 2.0  # no closer for this long past a move's own duration: the arm is being held
PROGRESS_M = 0.001
MIN_MOVE_S = 0.3
HAND_ACCEL = 0.5  # m/s², peak (the autopilot's careful operator's)
TURN_ACCEL = 2.0  # rad/s², peak
MIN_JERK_PEAK = 5.77  # peak acceleration of a minimum-jerk move, × distance / duration²
GRIP_CLOSE_S, GRIP_OPEN_S = 0.6, 0.4
# No still hold after closing nor after opening: the grip model has no settling (the pinch holds
# its full force the step it is taken) and a cube is let go early in the opening (grasp.py:
# RELEASE_OPENING of the span past the pinch), so a wait after either only costs the operator time.

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Step:
    kind: str  # move | grip | wait
    label: str  # what the twin is doing, for people (the overlay, the status bar)
    pose: Pose | None = None
    grip: float = 0.0
    seconds: float = 0.0
    line_up: bool = False  # a move: the pose the next move (straight down) starts from (straight_in)


@dataclass(frozen=True)
class Plan:
    goal: str
    steps: tuple[Step, ...] | None  # None: no approach the arm can follow
    why: str = ""


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


class Planning:
    """Runs plans on a worker thread (`threaded`) or at once; either way the caller polls a Future."""

    def __init__(self, threaded: bool):
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="assist-planner") if threaded else None

    def submit(self, job: Callable[[], Plan]) -> Future:
        if self._pool is not None:
            return self._pool.submit(job)
        done: Future = Future()
        try:
            done.set_result(job())
        except Exception as exc:  # noqa: BLE001 - handed to the poller, said as the refusal's reason
            done.set_exception(exc)
        return done

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def grasp_plan(planner: GraspPlanner, q, name: str, cube: Pose, place_centre, approach_m: float) -> Plan:
    plan = planner.plan(q, cube[0], yaw_of(cube[1]), place_centre, approach_m)
    if plan is None:
        return Plan(name, None, f"no approach to {name} the arm can follow from here")
    way = {label: (position, orientation) for label, position, orientation in plan.waypoints}
    return Plan(name, (Step("move", "lining up", way["above cube"], line_up=True), Step("move", "descending", way["grasp"]),
                       Step("grip", "closing", grip=1.0, seconds=GRIP_CLOSE_S), Step("move", "lifting", way["lift"])))


def place_plan(planner: GraspPlanner, q, release: Pose, approach_m: float, goal: str) -> Plan:
    over = (release[0] + approach_m * UP, release[1])
    seed = np.asarray(q, float)
    for pose in (over, release):
        res = planner.kin.solve(pose[0], pose[1], seed=seed, iterations=60)
        if not (res.position_error < REACH_TOL_M and res.angle_error < REACH_TOL_RAD):
            return Plan(goal, None, "the tower's top is out of the arm's reach with the cube held this way")
        seed = res.q
    return Plan(goal, (Step("move", "over the tower", over, line_up=True), Step("move", "setting down", release),
                       Step("grip", "opening", grip=0.0, seconds=GRIP_OPEN_S), Step("move", "retreating", over)))


def straight_in(start: Pose, over: Pose, down: Pose) -> bool:
    """The descent may start from `start` itself, the line-up move left out: the straight line
    from `start` to `down` crosses the line-up height within the arrival tolerance (ARRIVED_M,
    ARRIVED_RAD) of the line-up pose `over`, or `start` has arrived there already. Below that
    height it is then a descent the played line-up would have allowed too (one that ends
    anywhere within the tolerance goes straight down from there), and above it the hand stays
    over its goal; a hand coming in from the side, below the line-up height or turned, is lined
    up first."""
    position, over_at, down_at = (np.asarray(p[0], float) for p in (start, over, down))
    if angle_between(np.asarray(start[1], float), np.asarray(over[1], float)) >= ARRIVED_RAD:
        return False
    if np.linalg.norm(position - over_at) < ARRIVED_M:
        return True
    drop = position[2] - down_at[2]
    if position[2] < over_at[2] or drop <= 0.0:
        return False
    crossing = position + (position[2] - over_at[2]) / drop * (down_at - position)
    return float(np.linalg.norm(crossing - over_at)) < ARRIVED_M


class Approach:
    """Plays a plan's steps from `start` (the TCP target now) and `grip` at time `t`; `tcp`: where
    the TCP is now (it may trail the target)."""

    def __init__(self, steps, start: Pose, grip: float, t: float, speed: float, turn: float, tcp: Pose):
        self.steps, self.speed, self.turn = list(steps), speed, turn
        if len(self.steps) > 1 and self.steps[0].line_up:
            over, down = self.steps[0].pose, self.steps[1].pose
            # One move straight down instead of a stop above it (a minimum-jerk move's time grows
            # with the root of its length, so two moves cost more than the one); only if the TCP
            # is in that cone above the goal too: one still catching up from the side would
            # otherwise cut the corner, where the line-up's arrival would have waited for it.
            if straight_in(start, over, down) and straight_in(tcp, over, down):
                self.steps.pop(0)
        self.target = (np.asarray(start[0], float).copy(), np.asarray(start[1], float).copy())
        self.grip = float(grip)
        self.label = ""
        self._index = -1
        self._begin(t)

    def _begin(self, t: float) -> None:
        self._index += 1
        self._t0 = t
        self._from, self._grip_from = self.target, self.grip
        self._closest, self._closer_at = np.inf, t
        if self._index >= len(self.steps):
            return
        step = self.steps[self._index]
        self.label = step.label
        self._duration = step.seconds
        if step.kind == "move":
            dist = float(np.linalg.norm(step.pose[0] - self._from[0]))
            angle = angle_between(self._from[1], step.pose[1])
            # A minimum-jerk move peaks at 5.77·d/T² of acceleration: kept within the caps a
            # careful hand keeps to, so the arm follows the path rather than cutting it.
            self._duration = max(dist / self.speed, angle / self.turn, MIN_MOVE_S,
                                 np.sqrt(MIN_JERK_PEAK * dist / HAND_ACCEL), np.sqrt(MIN_JERK_PEAK * angle / TURN_ACCEL))

    @property
    def done(self) -> bool:
        return self._index >= len(self.steps)

    def update(self, t: float, tcp: Pose) -> str:
        """Advance to time t with the TCP where it is: "" while under way, "done", or why it failed.
        `target` and `grip` are then what to send."""
        while not self.done:
            status = self._advance(t, tcp)
            if status != "next":
                return status
            self._begin(t)
        return "done"

    def _advance(self, t: float, tcp: Pose) -> str:
        step, elapsed = self.steps[self._index], max(t - self._t0, 0.0)
        if step.kind == "grip":
            s = min(elapsed / step.seconds, 1.0)
            self.grip = self._grip_from + s * (step.grip - self._grip_from)
            return "next" if s >= 1.0 else ""
        if step.kind == "wait":
            return "next" if elapsed >= step.seconds else ""
        s = _min_jerk(elapsed / self._duration)
        self.target = (self._from[0] + s * (step.pose[0] - self._from[0]), quat_slerp(self._from[1], step.pose[1], s))
        if elapsed < self._duration:
            return ""
        short = float(np.linalg.norm(np.asarray(tcp[0]) - step.pose[0]))
        if short < ARRIVED_M and angle_between(np.asarray(tcp[1]), step.pose[1]) < ARRIVED_RAD:
            return "next"
        if short < self._closest - PROGRESS_M:
            self._closest, self._closer_at = short, t
        if t - max(self._closer_at, self._t0 + self._duration) > PATIENCE_S:
            return (f"the arm did not get there ({step.label}, {short * 1000:.0f} mm short): "
                    "the safety filter or a limit held it")
        return ""
