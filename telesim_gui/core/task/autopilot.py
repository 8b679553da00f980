"""The autopilot: a scripted operator who builds towers through the pose-to-motion pipeline.

It is a hand, not a joint setter: it says where the hand should be (and how closed the grip),
and the pipeline — clutch, filter, guard, IK, safety filter — moves the arm. It watches the TCP
as an operator watches the robot: a move ends when the TCP has arrived (or after a patience
timeout), then the grip closes or opens. It reads where each cube is when it goes for it, so a
cube that slid is still picked. What it means to do is its ground truth, to compare with what
the twin detects.

Its hand is ideal: straight, smooth, on time; given an `operator` (operator_model.py), a model
of a person's (delay, tremor, overshoot, bias, pauses, grip timing), judged by what they'd see.
With the twin's help (autopilot_assist.py) it holds the assist input above each goal, waits
while the twin grasps or places, and goes on from where the twin left the hand.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from telesim_gui.core.task.autopilot_assist import (
    ASSIST_WAIT_S,
    AssistWatch,
    HandOffset,
    skip_own_move,
)
from telesim_gui.core.task.autopilot_step import Step as _Step
from telesim_gui.core.task.autopilot_tower import heading, standing
from telesim_gui.core.task.grasp_plan import GraspPlanner
from telesim_gui.core.task.operator_model import HumanOperator, OperatorModel, Reach
from telesim_gui.core.task.operator_placing import CARRY_IN, LEAVE, SET_DOWN
from telesim_gui.core.twin.transforms import angle_between, quat_slerp, quat_to_matrix

HAND_SPEED = 0.25  # m/s: a careful operator's pace
TURN_SPEED = 1.2  # rad/s
HAND_ACCEL = 0.5  # m/s², peak
TURN_ACCEL = 2.0  # rad/s², peak
MIN_JERK_PEAK = 5.77  # peak acceleration of a minimum-jerk move, × distance / duration²
ARRIVED_M = 0.007
ARRIVED_RAD = np.radians(3.0)
PATIENCE_S = 2.0  # a move that has not arrived by then is given up on
CLEARANCE_M = 0.08  # above a cube or the tower before going down to it
RELEASE_GAP_M = 0.004  # how far above its resting place the cube is let go
GRIP_CLOSE_S = 0.6
GRIP_OPEN_S = 0.4
BIND_GRACE_S = 0.2  # the pipeline binds on the sample after the first; allow it this long
# A dropped or fallen cube is taken again this many times a tower before the cubes are put back:
# the paper's experimenter reset them only after a tower; bounded, so that a cube lying where no
# grasp fits cannot hold a session in one round.
RETAKES_PER_TOWER = 8
HOLD_WITHIN = 0.8  # of the assist's reach: near enough to hold the assist input (assisted_grasp)


@dataclass(frozen=True)
class Intent:
    kind: str  # pick | place | tower | reset
    t: float
    cube: str = ""


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


@dataclass
class AutopilotState:
    hand: tuple[np.ndarray, np.ndarray]
    grip: float = 0.0
    engage: bool = False
    assist: bool = False  # the assist input held (assisted_grasp)


class TowerAutopilot:
    """Stacks every cube on the target, in a fixed order, again and again.

    `cube_pose(name)` → (position, orientation) of a cube now; `arm_q()` → the arm's joints now;
    `reset_cubes()` puts the cubes back (what the experimenter does after a tower).
    `operator`: the human model that plays the hand (None: the ideal hand, as it always was).
    """

    def __init__(self, planner: GraspPlanner, task, start_pose, cube_pose: Callable, reset_cubes: Callable,
                 arm_q: Callable, order: list[str] | None = None, tower_height: Callable[[], int] = lambda: 0,
                 operator: OperatorModel | None = None):
        self.planner, self.task = planner, task
        self.cube_pose, self.reset_cubes, self.arm_q = cube_pose, reset_cubes, arm_q
        self.tower_height = tower_height
        self.order = order or self._default_order()
        self.state = AutopilotState((np.asarray(start_pose[0], float), np.asarray(start_pose[1], float)))
        self.intents: list[Intent] = []
        self.towers = 0
        self._steps: list[_Step] = []
        self._step: _Step | None = None
        self._step_started = 0.0
        self._from: tuple[np.ndarray, np.ndarray] | None = None
        self._grip_from = 0.0
        self._duration = 0.0
        self._engaged_at: float | None = None
        self.gave_up = 0  # moves that never arrived
        self.misses: list[tuple[float, float, float]] = []  # (t, metres, degrees) short when given up
        self._level = 0  # the next cube's place in the tower
        self.unplanned = 0  # cubes skipped: no path the arm could follow
        self._retakes = 0  # cubes taken again in this tower's round (a drop, a fall)
        self.reach: Reach | None = None  # the move under way, or the last one (for the operator)
        self.human: HumanOperator | None = None
        self.use_operator(operator)
        self._now = 0.0  # the real clock, which intents are stamped with (an operator's runs slower)
        self.assistance = "direct"  # the twin's help: direct, assisted_grasp or blend
        self.assist_reach_m = 0.0  # how near a cube the assist starts (assisted_grasp's reach_m)
        self.offset = HandOffset()  # where the hand goes for the pose meant, after a hand-back
        self.assisted = 0  # grasps and places the twin finished for the operator
        self.unassisted = 0  # ones it refused or left unfinished: the operator did them
        self._watch = AssistWatch()
        self._t_ideal = 0.0  # the script's clock at its last update

    def use_assistance(self, mode: str, reach_m: float = 0.0) -> None:
        """The twin helps in `mode` from now on (before the first update): with assisted_grasp
        the operator holds the assist input near each goal (`reach_m`: the assist's reach);
        direct and blend need none."""
        self.assistance, self.assist_reach_m = mode, reach_m

    def assist_event(self, kind: str, note: str, rebind_position, rebind_orientation) -> None:
        """The assistant's start or end (`note`: why it ended), with its re-bind offset after
        it. An end re-binds the hand: the operator's hand goes on from where it is, meaning
        from now on the pose the re-bind maps it to (autopilot_assist.py)."""
        if kind == "assist_start":
            self._watch.started = True
            return
        self._watch.ended = note
        out = self.offset.apply(self.state.hand)
        self.offset.invert(rebind_position, rebind_orientation)
        self.state.hand = self.offset.meant(out)
        if self._step is not None and self._step.kind == "move":
            self._begin(self._step, self._t_ideal)  # the move goes on from the pose now meant

    def use_operator(self, operator: OperatorModel | None) -> None:
        """Have the hand played by `operator` from now on (None: the ideal hand). Before the
        first update: a model taken on mid-run would start with the hand wherever it is."""
        self.human = HumanOperator(operator, self, self.planner.base_xy) if operator is not None else None

    @property
    def operator(self) -> OperatorModel | None:
        return self.human.model if self.human is not None else None

    def _default_order(self) -> list[str]:
        # Nearest the target first, so the farthest (hardest) cube goes on top, last.
        tx, ty = self.task.target.xy
        return sorted((c.name for c in self.task.cubes),
                      key=lambda n: np.hypot(*(np.array(self._layout(n).xy) - (tx, ty))))

    def _layout(self, name: str):
        return next(c for c in self.task.cubes if c.name == name)

    # --- planning a tower -------------------------------------------------------------------------
    def _plan_next(self) -> None:
        """The steps for the next cube, planned from where it and the arm are now; after the
        last cube, the tower."""
        task, size = self.task, self.task.cube_size
        standing = self.standing()
        if standing < self._level and self._retakes < RETAKES_PER_TOWER:
            # The last cube is not on the tower (dropped, or the tower fell): as the paper's
            # people did, take it (or the fallen ones) again where it lies, on the tower as it
            # stands; the cubes are put back only after a tower, or after that many retakes.
            self._level, self._retakes = standing, self._retakes + 1
        if self._level == len(self.order):
            self._level, self._retakes = 0, 0
            # A tower is marked only when it stands (a cube skipped or dropped left it short);
            # the cubes are put back all the same.
            mark = [] if standing < len(self.order) else [_Step("mark", mark="tower")]
            self._steps += [_Step("wait", seconds=1.0), *mark, _Step("reset"), _Step("wait", seconds=0.5)]
            return
        name = self.order[self._level]
        self._level += 1
        pos, orn = self.cube_pose(name)
        # Set on the tower as it stands, as a person looking at it would: after a drop, or a cube
        # knocked off, the count of cubes taken is not the tower's height (it let go in the air).
        level = self.standing(name)
        place = np.array([*task.target.xy, task.table.top_z + size / 2 + level * size + RELEASE_GAP_M])
        plan = self.planner.plan(self.arm_q(), pos, _yaw_of(orn), place, CLEARANCE_M)
        if plan is None:
            self.unplanned += 1  # nothing the arm can follow: skip this cube, as a person might
            return
        way = {label: (position, orientation) for label, position, orientation in plan.waypoints}
        toward = heading(self.task, self.order, self._level, self.cube_pose)
        # How high above the table the held cube's bottom is where it is let go, and over the tower.
        rest = level * size + RELEASE_GAP_M
        rooms = (rest, rest + float(way["over tower"][0][2] - way["release"][0][2]))
        if self.assistance == "assisted_grasp":
            self._steps += self._assisted_steps(way, name, place, level, toward, rooms)
            return
        self._steps += [
            _Step("move", way["above cube"]),
            _Step("move", way["grasp"]),
            _Step("grip", grip=1.0, seconds=GRIP_CLOSE_S),
            _Step("wait", seconds=0.2),
            _Step("mark", mark="pick", cube=name),
            _Step("move", way["lift"]),
            _Step("move", way["over tower"], purpose=CARRY_IN, room=rooms[1]),
            _Step("move", way["release"], cube=name, purpose=SET_DOWN, level=level, room=rooms[0]),
            _Step("grip", grip=0.0, seconds=GRIP_OPEN_S),
            _Step("wait", seconds=0.3),
            _Step("mark", mark="place", cube=name),
            _Step("move", way["retreat"], purpose=LEAVE, toward=toward),
        ]

    @staticmethod
    def _assisted_steps(way, name: str, rest: np.ndarray, level: int, toward: np.ndarray,
                        rooms: tuple[float, float]) -> list[_Step]:
        """Above the cube, the twin grasps; over the tower, the twin places; each with the
        operator's own steps to fall back on (autopilot_assist.py has the rule)."""
        grasp = (_Step("move", way["grasp"]), _Step("grip", grip=1.0, seconds=GRIP_CLOSE_S), _Step("wait", seconds=0.2))
        release = (_Step("move", way["release"], cube=name, purpose=SET_DOWN, level=level, room=rooms[0]),
                   _Step("grip", grip=0.0, seconds=GRIP_OPEN_S), _Step("wait", seconds=0.3))
        return [
            _Step("move", way["above cube"], near=name),
            _Step("assist", grip=1.0, cube=name, fallback=grasp),
            _Step("mark", mark="pick", cube=name),
            _Step("move", way["lift"], own=True),
            _Step("move", way["over tower"], near=name, rest=rest, purpose=CARRY_IN, room=rooms[1]),
            _Step("assist", grip=0.0, cube=name, fallback=release),
            _Step("mark", mark="place", cube=name),
            _Step("move", way["retreat"], purpose=LEAVE, toward=toward, own=True),
        ]

    def standing(self, carried: str = "") -> int:
        """How many cubes stand stacked on the target now (autopilot_tower.py), `carried` left out."""
        return standing(self.task, self.order, self.cube_pose, carried)

    # --- running ------------------------------------------------------------------------------------
    def update(self, t: float, tcp: tuple[np.ndarray, np.ndarray], *, allowed: bool = True,
               bound: bool = True) -> AutopilotState:
        """Where the hand is at time t, given where the TCP is now: the ideal hand, or the
        operator's playing of it (whose own clock then drives update_ideal)."""
        self._now = t
        if self.human is not None:
            return self.human.update(t, tcp, allowed=allowed, bound=bound)
        return self.update_ideal(t, tcp, allowed=allowed, bound=bound)

    def update_ideal(self, t: float, tcp: tuple[np.ndarray, np.ndarray], *, allowed: bool = True,
                     bound: bool = True) -> AutopilotState:
        """The ideal hand at time t, given where the TCP is (or is seen to be) now.

        `allowed`: the pipeline may be driven (the window's engage gate is open, no E-stop);
        `bound`: its clutch holds the hand. While not allowed, or once the pipeline has let go,
        the autopilot waits with its hand on the TCP and starts afresh from the tower as it is.
        """
        if self.human is None:  # called directly: t is the real clock too
            self._now = t
        self._t_ideal = t
        self._update_ideal(t, tcp, allowed, bound)
        if self.offset.identity:
            return self.state
        return AutopilotState(self.offset.apply(self.state.hand), self.state.grip, self.state.engage, self.state.assist)

    def _update_ideal(self, t: float, tcp, allowed: bool, bound: bool) -> None:
        """The hand meant at time t (`state`; where it goes out: HandOffset)."""
        if not allowed or (not bound and self._engaged_at is not None and t - self._engaged_at > BIND_GRACE_S):
            self._wait_on(tcp)
            return
        if self._engaged_at is None:
            # Engage goes out at once, with the hand exactly on the TCP (the pipeline binds the
            # clutch there: from then on hand pose and TCP target are the same thing). The grace
            # for binding counts from this sample, before any planning (which takes real time
            # when live).
            self._wait_on(tcp)
            self.state.engage = True
            self._engaged_at = t
            return
        self.state.engage = True
        while True:
            if self._step is None:
                if not self._steps:
                    self._plan_next()
                    if not self._steps:
                        return  # nothing plannable now: try again next sample
                self._begin(self._steps.pop(0), t)
            if not self._advance(t, tcp):
                return
            self._step = None

    def _wait_on(self, tcp) -> None:
        if self._engaged_at is not None or self._step is not None or self._steps:
            self._steps, self._step, self._engaged_at = [], None, None
            self._level = min(self.tower_height(), len(self.order))
        self.state = AutopilotState((np.asarray(tcp[0], float), np.asarray(tcp[1], float)), self.state.grip, False)

    def _begin(self, step: _Step, t: float) -> None:
        self._step, self._step_started = step, t
        if step.kind == "assist":
            self._watch = AssistWatch()
        self._from = (self.state.hand[0].copy(), self.state.hand[1].copy())
        self._grip_from = self.state.grip
        if step.kind == "move" and step.purpose == SET_DOWN:
            self._reaim(step)
        if step.kind == "move":
            dist = float(np.linalg.norm(step.pose[0] - self._from[0]))
            turn = angle_between(self._from[1], step.pose[1])
            # A minimum-jerk move peaks at 5.77·d/T² of acceleration: short moves done in a fixed
            # minimum time asked Baxter's shoulder for more than its caps, and the TCP sagged 3 cm
            # below a straight descent onto the tower while the arm caught up.
            self._duration = max(dist / HAND_SPEED, turn / TURN_SPEED, 0.3,
                                 np.sqrt(MIN_JERK_PEAK * dist / HAND_ACCEL), np.sqrt(MIN_JERK_PEAK * turn / TURN_ACCEL))
            self.reach = Reach(self._from[0].copy(), step.pose[0].copy(), t, self._duration, step.purpose,
                               self._grip_after(), step.toward, step.room)

    def _reaim(self, step: _Step) -> None:
        """Over the tower, look again: a cube below knocked off since the plan, the cube is set
        down that much lower (never higher: the way in was planned to clear the planned height)."""
        lower = step.level - self.standing(step.cube)
        if lower > 0:
            step.pose = (step.pose[0] - np.array([0.0, 0.0, lower * self.task.cube_size]), step.pose[1])
            step.level, step.room = step.level - lower, step.room - lower * self.task.cube_size

    def _grip_after(self) -> tuple[float, float] | None:
        """The grip change that follows the move begun (grip, seconds), or None."""
        following = self._steps[0] if self._steps else None
        return (following.grip, following.seconds) if following is not None and following.kind == "grip" else None

    def _advance(self, t: float, tcp) -> bool:
        """Play the current step at time t; True once it is over."""
        step, elapsed = self._step, t - self._step_started
        if step.kind == "move":
            s = _min_jerk(elapsed / self._duration)
            self.state.hand = (self._from[0] + s * (step.pose[0] - self._from[0]), quat_slerp(self._from[1], step.pose[1], s))
            if step.near and self._in_reach(step, tcp):
                return True  # near enough: the operator holds the assist input (the next step)
            if elapsed < self._duration:
                return False
            arrived = (np.linalg.norm(np.asarray(tcp[0]) - step.pose[0]) < ARRIVED_M
                       and angle_between(np.asarray(tcp[1]), step.pose[1]) < ARRIVED_RAD)
            if arrived:
                return True
            if elapsed > self._duration + PATIENCE_S:
                self.gave_up += 1
                self.misses.append((t, float(np.linalg.norm(np.asarray(tcp[0]) - step.pose[0])),
                                    float(np.degrees(angle_between(np.asarray(tcp[1]), step.pose[1])))))
                return True
            return False
        if step.kind == "grip":
            s = min(elapsed / step.seconds, 1.0)
            self.state.grip = self._grip_from + s * (step.grip - self._grip_from)
            return s >= 1.0
        if step.kind == "wait":
            return elapsed >= step.seconds
        if step.kind == "assist":
            return self._assist_step(step, elapsed)
        if step.kind == "mark":
            self.intents.append(Intent(step.mark, self._now, step.cube))
            if step.mark == "tower":
                self.towers += 1
            return True
        if step.kind == "reset":
            self.reset_cubes()
            self.intents.append(Intent("reset", self._now))
            return True
        raise ValueError(f"unknown autopilot step {step.kind!r}")


    def _in_reach(self, step: _Step, tcp) -> bool:
        """Clearly within the assist's reach (HOLD_WITHIN of it, as the operator judges it by eye,
        and a novice's eye is biased): the TCP of the cube to take, or the held cube of where it
        will rest. Holding early hands the twin the rest of the reach or the carry, tremor-free."""
        centre = np.asarray(self.cube_pose(step.near)[0], float)
        here = np.asarray(tcp[0], float) if step.rest is None else centre
        goal = centre if step.rest is None else step.rest
        return float(np.linalg.norm(here - goal)) < HOLD_WITHIN * self.assist_reach_m

    def _assist_step(self, step: _Step, elapsed: float) -> bool:
        """Hold the input still until the twin hands back (then meet its grip), or do it oneself."""
        watch = self._watch
        if watch.ended is None and (watch.started or elapsed <= ASSIST_WAIT_S):
            self.state.assist = True
            return False
        self.state.assist = False
        if watch.finished(step.grip):
            # The grip meets the twin's at once: the assistant keeps the twin's until it does.
            self.assisted += 1
            self.state.grip = step.grip
            skip_own_move(self._steps)
        else:
            self.unassisted += 1
            self._steps[:0] = list(step.fallback)
        return True


def _yaw_of(orientation) -> float:
    m = quat_to_matrix(np.asarray(orientation, float))
    return float(np.arctan2(m[1, 0], m[0, 0]))


