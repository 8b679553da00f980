"""The blend mode: the twin leans the operator's TCP target towards the goal it predicts.

Policy blending as in Dragan & Srinivasa (IJRR 2013), with their minimum-cost-to-goal predictor
(goal_predictor.py) fed the operator's own TCP target (what the hand alone would command):

    weight  = min(max_blend, confidence × gain × trust),   trust = exp(−excess / wander_m)
    target  = lerp(operator, goal, weight) for the position, slerp for the orientation

- goals: each free cube's grasp pose while the hand is empty, the tower's place pose for the held
  cube while it holds one (targets.py);
- confidence: the posterior's margin p(best) − p(second); with one goal (a cube in the hand) it
  is always 1, so `trust` — the path's detour from going straight for the goal, `excess_m` —
  is what lowers the weight when the operator heads elsewhere;
- the blend leans a hand only where that is safe: over its goal, or clear of what is under
  it and of what stands at the goal (`approach_m` above a cube or the tower's top there; over
  the bare table, the fingertips 0.4 of a cube's side above it). Between two safe poses (the hand's at the table, the
  goal's above the tower) the blend of them need not be one;
- a cube in the hand, where it may not lean near the tower the blend lifts: its aim rises
  towards `approach_m` over the place pose, from nothing 3 cube sides from the tower to all of it
  at 1.5 (a smooth ramp; unturned). The twin's own path to the tower goes over it; a cube carried
  in lower than the tower's top shoves the top cube off (the novice's low carry, most of its
  collapses). Not from the table: lifted at once after the grasp, the UR3's cubes slid out of
  the T42. The aim's offset from the operator's target glides at `speed_m_s` (its turn at
  `turn_rad_s`), so going from lifting to leaning over the tower does not make the target leap;
- the blend never pulls the hand down onto a goal: the goal's height is the operator's own,
  kept between the grasp (or release) height and `approach_m` above it. The twin lines the
  hand up over the cube and turns it; the descent is the operator's (pulled down onto a cube it
  was not yet over, the fingers pushed it into the table: seen in the first runs);
- a path that wandered is judged afresh when the hand pauses: once the best goal's excess is
  past `wander_m` (trust below 1/e) and the hand has been still (under PAUSE_SPEED_M_S) for
  PAUSE_S, the predictor starts again from there. Without it one detour would keep every later
  goal's excess, and the weight, near 0 until the next engage; gated on the pause, because a
  single goal (a cube in the hand) is certain again the moment the path restarts;
- a goal's point moves for the predictor only once its cube has moved half a cube's side: the
  fingers nudging a cube must not make the predictor start afresh (it does on any goal that
  moves 5 mm) just as the hand arrives; a goal that moves more than that while blended towards
  (a tower knocked over under the held cube) ends the blend at once rather than carry the
  target along by the weight's share of the leap;
- `max_blend` < 1 (the protocol refuses more): the operator always moves the target too, and
  can take it anywhere;
- continuity: the weight changes by at most `weight_rate`/s, and never faster than moves the
  target `speed_m_s` or turns it `turn_rad_s`; a new predicted goal is taken only once the weight
  has faded to 0 for the old one; it starts above START_WEIGHT and fades out below STOP_WEIGHT (a
  hysteresis: no flurry of starts and ends around one value). A goal that vanishes (the cube was
  picked), a disengage, a hold or the E-stop end it at once, and the wrapper re-binds.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.assist.goal_predictor import GoalPredictor
from telesim_gui.core.task.assist.modes import Proposal
from telesim_gui.core.task.assist.targets import TOWER, TaskTargets
from telesim_gui.core.twin.transforms import angle_between, quat_slerp

START_WEIGHT = 0.10  # the weight the blend must be worth to start
STOP_WEIGHT = 0.05  # below this it fades out
MAX_DT_S = 0.05  # a gap in the samples does not let the weight leap
MOVED_OF_CUBE = 0.5  # of a cube's side: a goal this far from its point is given a new point
OVER_OF_CUBE = 0.5  # of a cube's side: the hand this near its goal horizontally is over it
PAUSE_SPEED_M_S = 0.02  # the operator's target slower than this is still …
PAUSE_S = 0.25  # … and still this long is a pause
# The goals (cube poses read from the physics, grasp orientations) are read again this often, not
# every sample: they cost about as much as a pipeline cycle, and cubes at rest do not move.
GOALS_EVERY_S = 0.05
LIFT_FROM_OF_CUBE = 3.0  # of a cube's side from the tower: a held cube carried in low starts to be lifted here …
LIFT_FULL_OF_CUBE = 1.5  # … and is lifted all the way here, before its edge can meet the top cube's (1 side)

Pose = tuple[np.ndarray, np.ndarray]


class BlendAssist:
    def __init__(self, settings: Assistance, targets: TaskTargets):
        self.settings, self.targets = settings, targets
        self.predictor = GoalPredictor(scale_m=settings.scale_m)
        self.goal: str | None = None  # the goal the weight pulls towards
        self.goal_q: np.ndarray | None = None
        self.weight = 0.0
        self._t: float | None = None
        self._points: dict[str, np.ndarray] = {}  # the goals' points as the predictor knows them
        self._still_since: float | None = None
        self._last_hand: np.ndarray | None = None
        self._goals: dict | None = None
        self._goals_at = -np.inf
        self._moved: set[str] = set()  # goals whose point moved half a cube at the last reading
        self._offset: np.ndarray | None = None  # the aim less the operator's target, as glided
        self._aim_q: np.ndarray | None = None

    @property
    def active(self) -> bool:
        return self.weight > 0.0

    def step(self, t: float, operator_tcp: Pose | None, last_tcp: Pose | None, last_grip: float,
             assist: bool, why: str) -> Proposal:
        if why:
            return self.stop(why)
        dt = min(max(t - self._t, 0.0), MAX_DT_S) if self._t is not None else 0.0
        self._t = t
        goals = self._current_goals(t, operator_tcp[1])
        prediction = self.predictor.update(operator_tcp[0])
        if self._paused(t, dt, operator_tcp[0]) and prediction.excess_m > self.settings.wander_m:
            self.predictor.reset(operator_tcp[0])
            prediction = self.predictor.update(operator_tcp[0])
        predicted, confidence = prediction.goal, prediction.confidence
        if self.goal is not None and self.goal not in goals:  # picked, placed: it is no goal now
            return self.stop(f"{self.goal} is no longer a goal")
        if self.goal is not None and self.goal in self._moved:  # knocked over, pushed away: not followed
            return self.stop(f"{self.goal} moved")
        s = self.settings
        clear: dict[str, bool] = {}  # each goal's _clear at this sample, asked at most once (it reads the cubes)

        def is_clear(name: str) -> bool:
            if name not in clear:
                clear[name] = self._clear(operator_tcp[0], goals[name])
            return clear[name]

        wanted = 0.0
        if predicted is not None and (predicted == TOWER or is_clear(predicted)):
            trust = float(np.exp(-prediction.excess_m / s.wander_m))
            wanted = min(s.max_blend, confidence * s.gain * trust)
        if self.weight == 0.0:
            self.goal = predicted if wanted >= START_WEIGHT else None
        if self.goal is None:
            return Proposal(False, goal=predicted or "", confidence=confidence)
        toward = wanted if self.goal == predicted and wanted >= STOP_WEIGHT else 0.0
        was = self.weight > 0.0
        goal = self._glided(self._aim(goals[self.goal], operator_tcp, is_clear(self.goal)), operator_tcp, dt,
                            fresh=not was)
        self.weight = self._slewed(toward, dt, operator_tcp, goal)
        if self.weight == 0.0:
            faded, self.goal = self.goal, None
            note = f"the blend towards {faded} faded out" if was else ""
            return Proposal(False, goal=predicted or "", confidence=confidence, note=note)
        self.goal_q = goals[self.goal].pose[1]
        w = self.weight
        pose = (operator_tcp[0] + w * (goal[0] - operator_tcp[0]), quat_slerp(operator_tcp[1], goal[1], w))
        return Proposal(True, pose, None, self.goal, confidence, w, "blending" if toward > 0 else "fading")

    def _clear(self, hand, goal) -> bool:
        """May the blend lean the hand towards `goal` (a Goal) from `hand` now? Over it
        (within OVER_OF_CUBE of a cube's side), always: lining up and turning for the descent.
        Elsewhere only once the hand is clear of what is under it and of what stands at the
        goal (clear_height at both): the
        goal's approach pose is a safe pose and the hand's own is, but a pose between them need
        not be — leaned sideways straight after a grasp, the fingers still at the table met it
        (the safety filter's table plane held Baxter, 4 holds in 2 minutes), and after a place,
        still around the cube just set down, they knocked the tower over."""
        hand = np.asarray(hand, float)
        if np.linalg.norm(goal.pose[0][:2] - hand[:2]) <= OVER_OF_CUBE * self.targets.size:
            return True
        # Clear of what is under the hand and of what stands at the goal: leaned towards the
        # tower from beside it, lower than its top, a held cube is swept into the top cube
        # (the UR3's blend collapsed 28 towers where direct control collapsed 21).
        approach, targets = self.settings.approach_m, self.targets
        return bool(hand[2] >= targets.clear_height(hand, approach, goal.name)
                    and hand[2] >= targets.clear_height(goal.pose[0], approach, goal.name))

    def _aim(self, goal, operator_tcp: Pose, clear: bool) -> Pose:
        """Where the twin would take the hand now: to the goal (levelled) where `_clear` lets it
        lean (`clear`, as step() asked it). Otherwise, the hand empty, nowhere (the hand's own pose: a weight fading out moves
        nothing); a cube in the hand, up towards `approach_m` over its place pose, unturned, by
        a share that rises smoothly from 0 at LIFT_FROM_OF_CUBE cube sides from the tower to 1 at
        LIFT_FULL_OF_CUBE. A cube carried in lower than the tower's top is the collapse
        (docs/assistance.md, "Collapses"): the twin's own path to the place goes over the tower,
        not into it. Only near it: lifted from the table at once, the UR3's cubes slid out of the
        T42 as it rose (every grasp of two 10-minute UR3 novices, and the expert's)."""
        hand = np.asarray(operator_tcp[0], float)
        if clear:
            return self._level(goal.pose, hand)
        if goal.name != TOWER:  # an empty hand where it may not lean: the weight fades on the hand itself
            return hand, np.asarray(operator_tcp[1], float)
        size = self.targets.size
        near = (LIFT_FROM_OF_CUBE * size - float(np.linalg.norm(goal.point[:2] - hand[:2]))) / (
            (LIFT_FROM_OF_CUBE - LIFT_FULL_OF_CUBE) * size)
        ramp = float(np.clip(near, 0.0, 1.0))
        ramp = ramp * ramp * (3.0 - 2.0 * ramp)  # smooth at both ends: no jolt to shake the cube loose
        top = float(goal.pose[0][2]) + self.settings.approach_m
        return np.array([hand[0], hand[1], hand[2] + ramp * max(top - hand[2], 0.0)]), np.asarray(operator_tcp[1], float)

    def _glided(self, aim: Pose, operator_tcp: Pose, dt: float, fresh: bool) -> Pose:
        """The aim as the blend follows it: its offset from the operator's target changes by at
        most `speed_m_s`, its orientation turns by at most `turn_rad_s`, so that switching
        between lifting and leaning never makes the target leap by the weight's share of the
        difference. An offset, not a point: the aim's height follows the operator's descent over
        a goal at once (`_level`), and must not lag behind it."""
        s, hand = self.settings, np.asarray(operator_tcp[0], float)
        offset = aim[0] - hand
        if fresh or self._offset is None:
            self._offset, self._aim_q = offset, aim[1]
        else:
            change = offset - self._offset
            norm, reach = float(np.linalg.norm(change)), s.speed_m_s * dt
            self._offset = self._offset + (change if norm <= reach else change * (reach / norm))
            angle = angle_between(self._aim_q, aim[1])
            turn = s.turn_rad_s * dt
            self._aim_q = aim[1] if angle <= turn else quat_slerp(self._aim_q, aim[1], turn / angle)
        return hand + self._offset, self._aim_q

    def _level(self, pose: Pose, hand) -> Pose:
        """The goal at the hand's own height, kept between its own and approach_m above it."""
        z = float(np.clip(hand[2], pose[0][2], pose[0][2] + self.settings.approach_m))
        return np.array([pose[0][0], pose[0][1], z]), pose[1]

    def _current_goals(self, t: float, near) -> dict:
        if self._goals is None or not 0.0 <= t - self._goals_at < GOALS_EVERY_S:
            keep = (self.goal, self.goal_q) if self.goal is not None else None
            self._goals, self._goals_at = self.targets.goals(near, keep), t
            self.predictor.set_goals(self._steady_points(self._goals))
        return self._goals

    def _paused(self, t: float, dt: float, hand) -> bool:
        hand = np.asarray(hand, float)
        moving = self._last_hand is None or (dt > 0 and np.linalg.norm(hand - self._last_hand) > PAUSE_SPEED_M_S * dt)
        self._last_hand = hand
        if moving:
            self._still_since = None
            return False
        if self._still_since is None:
            self._still_since = t
        return t - self._still_since >= PAUSE_S

    def _steady_points(self, goals) -> dict[str, np.ndarray]:
        moved = MOVED_OF_CUBE * self.targets.size
        points, self._moved = {}, set()
        for name, goal in goals.items():
            known = self._points.get(name)
            if known is not None and np.linalg.norm(goal.point - known) <= moved:
                points[name] = known
            else:
                points[name] = goal.point
                if known is not None:
                    self._moved.add(name)
        self._points = points
        return points

    def _slewed(self, toward: float, dt: float, operator_tcp: Pose, goal: Pose) -> float:
        s = self.settings
        distance = float(np.linalg.norm(goal[0] - operator_tcp[0]))
        angle = angle_between(operator_tcp[1], goal[1])
        rate = min(s.weight_rate, s.speed_m_s / max(distance, 1e-9), s.turn_rad_s / max(angle, 1e-9))
        step = rate * dt
        return float(np.clip(toward, self.weight - step, self.weight + step))

    def stop(self, why: str) -> Proposal:
        was = self.weight > 0.0
        self.goal, self.goal_q, self.weight, self._t = None, None, 0.0, None
        self._offset = self._aim_q = None
        self._still_since, self._last_hand = None, None
        self._goals, self._goals_at = None, -np.inf
        self.predictor.reset()  # the next engage is judged from where the hand is then
        return Proposal(False, note=why if was else "")

    def close(self) -> None:
        self.stop("closed")

