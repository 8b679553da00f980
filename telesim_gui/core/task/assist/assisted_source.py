"""The assisting pose source: between the operator's source and the pipeline, it emits the
operator's own samples (direct), the twin's approach (assisted_grasp) or a blend of the two.

It emits ordinary hand samples, so the pipeline's input guard, filter, clutch, IK and safety
filter decide what moves, as for any source: nothing here commands a joint. `Assistant` does
the work one operator sample at a time (the headless run calls it directly); `AssistedSource`
is a PoseSource wrapping another one with it (the window's session).

- **Direct** hands every sample on untouched (the same object).
- Otherwise the emitted samples are in the robot frame, and always continuous: when assistance
  ends — the plan done, the input let go, a disengage, a hold, the E-stop (in the same sample)
  — the wrapper re-binds (hand_space.Rebind): from then on it emits the operator's pose moved by
  an offset that makes the first one equal to the last one, so the TCP target does not jump.
- The grip, after the twin closed or opened it, stays where the twin left it until the
  operator's own grip comes to it (within GRIP_PICKUP, or crossing it) or, having come as near
  as it will, turns back by GRIP_PICKUP: a cube handed back held is not dropped because the
  operator's finger was not on the trigger, and a hand that never closes all the way (a glove
  closed part of the way) still opens the gripper when it opens.
- A sample the pipeline would not follow (tracking lost, malformed) is handed on untouched,
  to be rejected and counted there, and ends assistance: the wrapper never turns a bad sample
  into a good one, nor makes samples of its own (a silent source stays silent, for the watchdog).

Per sample it reports `state` (AssistState, replaced whole) and queues start and end as
AssistEvents for the caller to drain (`take_events`), which the study logs as events of kinds
assist_start and assist_end, source auto. Call `process` from one thread: the pipeline's.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.pose_source import PoseSource, SourceStatus
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.motion.input_guard import GRIP_TOLERANCE, MAX_POSITION_M
from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.assist.approach import Planning
from telesim_gui.core.task.assist.assisted_grasp import GraspAssist
from telesim_gui.core.task.assist.blend import BlendAssist
from telesim_gui.core.task.assist.hand_space import HandMap, Rebind
from telesim_gui.core.task.assist.modes import Proposal
from telesim_gui.core.task.assist.targets import TaskTargets, grasp_lift, grasp_tilts
from telesim_gui.core.task.grasp_plan import GraspPlanner
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld

GRIP_PICKUP = 0.1  # the operator's grip takes over once this near the grip the twin left
QUAT_TOLERANCE = 0.05  # the pipeline's input guard's: a quaternion further from unit is rejected there

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class AssistState:
    """What the twin does for the operator this sample (the overlay, the status bar, /assist/state)."""

    mode: str = "direct"
    active: bool = False  # the emitted pose is not the operator's own
    goal: str = ""  # the cube (or "tower") it helps towards, or the one predicted
    confidence: float = 0.0  # the goal predictor's (blend); 1 while the twin approaches (assisted_grasp)
    weight: float = 0.0  # the twin's share of the target: 0 … max_blend (blend), 1 approaching
    phase: str = ""  # planning, lining up, descending, closing, …, blending, fading
    note: str = ""  # why it last ended or did not start
    t: float = 0.0  # the operator sample's `received`


@dataclass(frozen=True)
class AssistEvent:
    kind: str  # assist_start | assist_end
    t: float  # the operator sample's `received` (this machine's monotonic clock; sim time headless)
    mode: str
    goal: str
    note: str = ""  # for an end: why


@dataclass
class AssistInputs:
    """What the wrapper reads, each a callable so it sees the pipeline as it is now."""

    to_robot: Callable[[PoseSample], PoseSample]  # the pipeline's frame map
    clutch: Callable[[], object]  # the pipeline's ClutchState
    tcp: Callable[[], Pose]  # the arm's TCP now (the task twin's, as the operator sees it)
    arm_q: Callable[[], np.ndarray]  # the arm's joints now
    stopped: Callable[[], str]  # why nothing may move now ("E-stop", a gate, a hold) or ""

    @classmethod
    def of(cls, pipeline, task, estop: Callable[[], bool] = lambda: False) -> AssistInputs:
        """From a MotionPipeline and its TaskTwin; `estop()`: a latch the pipeline may not have
        acted on yet (the window's trip counter)."""

        def stopped() -> str:
            if estop() or pipeline.estopped:
                return "E-stop"
            if not pipeline.operator_enabled:
                return "the engage gate is closed"
            if pipeline.robot_hold:
                return pipeline.robot_hold
            if pipeline.pending_limits is not None:
                return "new limits are being applied"
            return ""

        return cls(to_robot=lambda sample: pipeline.mapper.map(sample), clutch=lambda: pipeline.clutch,
                   tcp=task.tcp_pose, arm_q=lambda: pipeline.q.copy(), stopped=stopped)


def well_formed(sample: PoseSample) -> PoseSample | None:
    """The robot-frame sample with a unit quaternion, or None where the pipeline's guard would
    reject it on its own (tracking lost, wrong shape, not finite, not a rotation, grip out of range)."""
    if not sample.valid or sample.frame != "robot":
        return None
    try:
        p = np.array(sample.position, dtype=float)
        q = np.array(sample.orientation, dtype=float)
        numbers = (float(sample.t), float(sample.grip))
    except (TypeError, ValueError, OverflowError):
        return None
    if p.shape != (3,) or q.shape != (4,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        return None
    norm = float(np.linalg.norm(q))
    if not all(map(math.isfinite, numbers)) or np.max(np.abs(p)) > MAX_POSITION_M:
        return None
    if norm == 0.0 or abs(norm - 1.0) > QUAT_TOLERANCE or not -GRIP_TOLERANCE <= numbers[1] <= 1 + GRIP_TOLERANCE:
        return None
    return replace(sample, position=p, orientation=q / norm, grip=min(max(numbers[1], 0.0), 1.0))


class Assistant:
    def __init__(self, settings: Assistance, inputs: AssistInputs | None = None, helper=None, closing=()):
        """`helper`: the mode's (GraspAssist, BlendAssist; None for direct); `closing`: what
        close() closes after it (the planner's world, its thread). Build with `build`."""
        self.settings, self.inputs, self.helper = settings, inputs, helper
        self.mode = settings.mode if helper is not None else "direct"
        self._closing = list(closing)
        self.state = AssistState(self.mode)
        self._events: deque[AssistEvent] = deque(maxlen=1000)
        self.forget()

    @classmethod
    def build(cls, settings: Assistance, loaded: LoadedProfile, task, inputs: AssistInputs, *,
              threaded: bool = True) -> Assistant:
        """The assistant for `settings`: its own twin world to plan on (the pipeline's is the
        pipeline's), planning on a worker thread if `threaded` (live) or at once (simulated)."""
        if settings.mode == "direct":
            return cls(settings, inputs)
        helper, closing = _helper_for(settings, loaded, task, inputs, threaded)
        return cls(settings, inputs, helper, closing)

    @classmethod
    def for_pipeline(cls, settings: Assistance, loaded: LoadedProfile, pipeline, task, *,
                     estop: Callable[[], bool] = lambda: False, threaded: bool = True) -> Assistant:
        return cls.build(settings, loaded, task, AssistInputs.of(pipeline, task, estop), threaded=threaded)

    def forget(self) -> None:
        """A new source (or a new trial): no offset, nothing emitted yet, no assistance."""
        if self.helper is not None:
            self.helper.stop("a new pose source")
        self.rebind = Rebind()
        self._emitted: Pose | None = None
        self._grip = 0.0
        self._grip_hold: float | None = None
        self._grip_side = 0.0
        self._grip_nearest = np.inf  # the operator's grip's nearest approach to the one held
        self._rebind_next = False
        self._last_in: PoseSample | None = None
        self._last_out: PoseSample | None = None
        self.state = AssistState(self.mode)

    def answered(self, emitted: PoseSample | None) -> PoseSample | None:
        """The operator's sample `emitted` was made from (`emitted` itself if it is not the last)."""
        return self._last_in if emitted is not None and emitted is self._last_out else emitted

    def take_events(self) -> list[AssistEvent]:
        """The starts and ends since the last call, oldest first (from any thread)."""
        out = []
        while self._events:
            out.append(self._events.popleft())
        return out

    # --- one sample -------------------------------------------------------------------------------
    def process(self, sample: PoseSample | None) -> PoseSample | None:
        """The sample to hand the pipeline for the operator's `sample` (the same answer for the
        same sample: the pipeline recognises a new sample by identity)."""
        if self.helper is None:
            return sample
        if sample is None:
            self._end_unseen(self.state.t, "no sample from the pose source")
            self._last_in = self._last_out = None
            return None
        if sample is self._last_in:
            return self._last_out
        self._last_in = sample
        self._last_out = self._process(sample)
        return self._last_out

    def _process(self, sample: PoseSample) -> PoseSample:
        robot = well_formed(self.inputs.to_robot(sample))
        if robot is None:
            self._end_unseen(sample.received, "a sample the pipeline does not follow (tracking lost or malformed)")
            return sample
        raw = (robot.position, robot.orientation)
        if self._rebind_next and self._emitted is not None:
            self.rebind.to(raw, self._emitted)
        self._rebind_next = False
        operator = self.rebind.apply(raw)
        hands = HandMap(self.inputs.clutch())
        why = self._why_not(robot, hands)
        last = self._emitted if self._emitted is not None else operator
        operator_tcp = hands.tcp(operator) if hands.bound else None
        last_tcp = hands.tcp(last) if hands.bound else None
        proposal = self.helper.step(float(robot.t), operator_tcp, last_tcp, self._grip, bool(robot.assist), why)
        was = self.state.active
        if proposal.active:
            pose = hands.hand(proposal.pose)
            grip = proposal.grip if proposal.grip is not None else self._operator_grip(robot.grip)
            if not was:
                self._event("assist_start", robot.received, proposal.goal)
        else:
            if was:
                # The hand-back: from now on the operator's pose maps to the last one emitted.
                self.rebind.to(raw, last)
                operator = last
                self._hold_grip()
                self._event("assist_end", robot.received, self.state.goal, proposal.note or why)
            pose = operator
            grip = self._operator_grip(robot.grip)
        self._emitted, self._grip = (pose[0].copy(), pose[1].copy()), grip
        self.state = self._state(proposal, robot.received)
        return replace(robot, position=pose[0].copy(), orientation=pose[1].copy(), grip=grip)

    def _why_not(self, robot: PoseSample, hands: HandMap) -> str:
        stopped = self.inputs.stopped()
        if stopped:
            return stopped
        if not robot.engage:
            return "disengaged"
        if not hands.bound:
            return "the clutch holds no hand"
        return ""

    def _state(self, proposal: Proposal, t: float) -> AssistState:
        note = proposal.note or (self.state.note if not proposal.active else "")
        return AssistState(self.mode, proposal.active, proposal.goal, proposal.confidence,
                           proposal.weight if proposal.active else 0.0, proposal.phase, note, t)

    def _end_unseen(self, t: float, why: str) -> None:
        """Assistance ends on a sample that is not followed: the re-bind waits for the next good one."""
        if self.state.active:
            self.helper.stop(why)
            self._rebind_next = True
            self._hold_grip()
            self._event("assist_end", t, self.state.goal, why)
            self.state = AssistState(self.mode, note=why, t=t)

    # --- the grip ---------------------------------------------------------------------------------
    def _hold_grip(self) -> None:
        self._grip_hold, self._grip_side, self._grip_nearest = self._grip, 0.0, np.inf

    def _operator_grip(self, grip: float) -> float:
        hold = self._grip_hold
        if hold is None:
            return float(grip)
        side, gap = float(np.sign(grip - hold)), abs(grip - hold)
        self._grip_nearest = min(self._grip_nearest, gap)
        met = gap <= GRIP_PICKUP or (self._grip_side and side != self._grip_side)
        if met or gap >= self._grip_nearest + GRIP_PICKUP:  # met, crossed or turned back: the operator's
            self._grip_hold = None
            return float(grip)
        self._grip_side = side
        return hold

    def _event(self, kind: str, t: float, goal: str, note: str = "") -> None:
        self._events.append(AssistEvent(kind, float(t), self.mode, goal, note))

    def close(self) -> None:
        if self.helper is not None:
            self.helper.close()
        for close in self._closing:
            close()
        self._closing = []


def _helper_for(settings: Assistance, loaded: LoadedProfile, task, inputs: AssistInputs, threaded: bool):
    """The mode's helper on a twin world of its own, and what closes them (planner thread first)."""
    profile = loaded.profile
    world = TwinWorld(profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    collision = CollisionModel(world, kin, disabled=disabled_pairs(profile, loaded.path.parent))
    planner = GraspPlanner(kin, profile.model.base.xyz[:2], collision)
    if settings.mode == "assisted_grasp":
        planning = Planning(threaded)
        targets = TaskTargets(task, planner, lift_m=0.0)  # each approach is planned in full
        return GraspAssist(settings, targets, planning, inputs.tcp, inputs.arm_q), [planning.close, world.close]
    targets = TaskTargets(task, planner, grasp_lift(planner, profile.task), grasp_tilts(planner, profile.task))
    return BlendAssist(settings, targets), [world.close]


class AssistedSource(PoseSource):
    """Another pose source with the assistant between it and the pipeline. Its status is the
    inner source's; latest() never raises: an assistant that fails falls back to the operator's
    own samples (whose jump, if any, the pipeline's guard catches: the clutch lets go)."""

    def __init__(self, inner: PoseSource, assistant: Assistant):
        super().__init__(inner.name)
        self.inner, self.assistant = inner, assistant
        self.watchdog_s = inner.watchdog_s
        self.failed: str | None = None

    def connect(self) -> None:
        self.assistant.forget()
        self.inner.connect()

    def close(self) -> None:
        self.inner.close()

    def latest(self) -> PoseSample | None:
        sample = self.inner.latest()
        if self.failed is not None:
            return sample
        try:
            return self.assistant.process(sample)
        except Exception as exc:  # noqa: BLE001 - latest() must not raise; the status says why
            self.failed = f"assistance stopped: {type(exc).__name__}: {exc}"
            return sample

    def wait_for_sample(self, after: PoseSample | None, timeout: float) -> bool:
        # `after` is one of ours: wait on the operator's sample it answered.
        return self.inner.wait_for_sample(self.assistant.answered(after), timeout)

    def status(self) -> SourceStatus:
        status = self.inner.status()
        return replace(status, last_error=self.failed) if self.failed else status

    @property
    def state(self) -> AssistState:
        return self.assistant.state

