"""The pose-to-motion pipeline: one `step()` turns the newest sample into one safe joint command.

    sample ─► input guard ─► frame map ─► One Euro filter ─► clutch ─► IK ─► safety filter ─► command
                    └─ jumps and the watchdog release the clutch; the gripper follows the grip

`step()` is deterministic given its inputs and the time, so tests drive it with a fake clock;
PipelineRunner calls it at the pipeline rate in a worker thread. Nothing here draws, writes
files or waits: the loop shares its interpreter with the GUI (see the GIL measurement).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.messages.timing import StageTimes
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.motion.clutch import ClutchState
from telesim_gui.core.motion.frame_map import FrameMapper
from telesim_gui.core.motion.gripper_map import GripperMapper
from telesim_gui.core.motion.ik_tracker import IkTracker
from telesim_gui.core.motion.input_guard import CLOCK_RESET, InputGuard, Kind
from telesim_gui.core.motion.joint_limiter import JointLimiter
from telesim_gui.core.motion.live_limits import IK_STEP_OVER_CAP, LiveLimits
from telesim_gui.core.motion.one_euro import PoseFilter
from telesim_gui.core.motion.safety_filter import SafetyFilter
from telesim_gui.core.motion.watchdog import Watchdog
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld

DEFAULT_RATE_HZ = 500.0
HOLD_EPISODE_GAP_S = 0.25
MAX_SAMPLE_GAP_S = 0.05  # samples further apart than this give no velocity to carry forward
VELOCITY_CUTOFF_HZ = 4.0
EXTRAPOLATE_MAX_S = 1 / 60  # carry the hand forward at most this long past its last sample


@dataclass
class PipelineSettings:
    rate_hz: float = DEFAULT_RATE_HZ
    motion_scale: float = 1.0
    max_jump_m: float = 0.05
    max_jump_deg: float = 20.0
    watchdog_s: float = 0.1


@dataclass
class PipelineCounters:
    rejected: dict[str, int] = field(default_factory=dict)
    jumps: int = 0
    watchdog_trips: int = 0
    holds: int = 0  # episodes: a blocked command after one that tracked


class MotionPipeline(LiveLimits):
    def __init__(self, loaded: LoadedProfile, settings: PipelineSettings | None = None):
        self.loaded = loaded
        self.profile = profile = loaded.profile
        self.settings = s = settings or PipelineSettings()
        self.dt = 1.0 / s.rate_hz
        self.world = TwinWorld(profile, loaded.urdf_path)
        self.kin = ArmKinematics(self.world)
        self.collision = CollisionModel(self.world, self.kin,
                                        disabled=disabled_pairs(profile, loaded.path.parent))
        self.mapper = FrameMapper(profile.controller_mapping)
        self.guard = InputGuard(s.max_jump_m, s.max_jump_deg)
        self.filter = PoseFilter(profile.input_filter)
        self.clutch = ClutchState(s.motion_scale)
        self.watchdog = Watchdog(s.watchdog_s)
        caps = np.array([j.velocity for j in profile.arm.joints]) * profile.safety.speed_scale
        self.ik = IkTracker(self.kin, joint_step_cap=IK_STEP_OVER_CAP * caps * self.dt)
        self.safety = SafetyFilter(JointLimiter(profile, self.dt), self.collision)
        self.gripper = GripperMapper(profile.gripper)
        self.q = self.kin.home.copy()
        self.v = np.zeros_like(self.q)
        self.hand: tuple[np.ndarray, np.ndarray] | None = None  # filtered, robot frame
        self.grip: float | None = None
        self.estopped = False
        # The window's engage toggle: a gate on the device's own button, so the experimenter can
        # take control away from a participant whatever the device says.
        self.operator_enabled = True
        self.homing = False  # driving to home through the safety filter (while disengaged)
        # Why the real robot keeps the arm still (no joint states yet, or it left the twin): a
        # gate like the window's, set by the controller's RobotSync; empty when all is well.
        self.robot_hold = ""
        self.target: tuple[np.ndarray, np.ndarray] | None = None  # the TCP target while engaged
        # With a window, every hold, stop or loss also closes the window's gate: the experimenter's
        # Engage is the deliberate restart, also for sources with no engage input of their own.
        # Headless runs keep False (the device's own fresh press re-binds).
        self.close_gate_on_hold = False
        # Limits applied live while a joint moves towards a new limit: the arm brakes first, within
        # its caps, and they apply once it is still (on_limits(None or why) says when).
        self.pending_limits = None
        self.on_limits = None
        # The gripper command last released: it moves only with a command that tracks, passed by
        # every gate and by the safety filter (which checked that gripper opening too).
        self.gripper_out = self.gripper.last
        self.counters = PipelineCounters()
        self.times = StageTimes()
        self._last_sample: PoseSample | None = None
        self._hand_prev: tuple[float, np.ndarray] | None = None
        self._hand_v = np.zeros(3)
        self._hand_at = 0.0
        self._q_ik: np.ndarray | None = None
        self._last_blocked_at = -np.inf
        self._last_reason = ""
        self._stop_unseen = False

    def reset(self) -> None:
        """Back to home at rest, disengaged, every stage's memory cleared (a new trial)."""
        self.q = self.kin.home.copy()
        self.v = np.zeros_like(self.q)
        self.clutch = ClutchState(self.settings.motion_scale)
        self.guard.reset()
        self.filter.reset()
        self.watchdog.reset()
        self.safety.limiter.forget_target()
        self.collision.invalidate()
        self.hand, self.grip = None, None
        self._last_sample, self._last_reason = None, ""
        self._hand_prev, self._hand_v, self._hand_at = None, np.zeros(3), 0.0
        self._q_ik = None
        self._last_blocked_at = -np.inf
        self.homing = False
        self.pending_limits = None
        self.gripper_out = self.gripper.last

    # --- E-stop ----------------------------------------------------------------------------------
    def estop(self) -> None:
        """Latch: no command tracks a target until reset_estop(), and the clutch lets go.

        Safe to call from any thread: it only sets flags; step() (on the pipeline's thread)
        releases the clutch, so the clutch is never changed under a running step.
        """
        self.estopped = True
        self.homing = False
        # Remembered until step() has let go: a reset that lands before the next cycle must not
        # leave the clutch bound through a press and a reset.
        self._stop_unseen = True

    def reset_estop(self) -> None:
        self.estopped = False

    # --- from the window ------------------------------------------------------------------------
    def set_operator_enabled(self, on: bool) -> None:
        self.operator_enabled = on
        if not on:
            self.clutch.release("disengaged from the window")

    def _release_for_hold(self, why: str) -> None:
        """The clutch lets go because of a hold (not the operator's own release)."""
        self.clutch.release(why)
        if self.close_gate_on_hold:
            self.operator_enabled = False

    def forget_source(self) -> None:
        """A new pose source: forget the old one's clock, pose and motion, and let go."""
        self.guard.reset()
        self.filter.reset()
        self.hand, self._hand_prev, self._hand_v = None, None, np.zeros(3)
        self.clutch.release("a new pose source: engage again")

    def adopt(self, q) -> str | None:
        """Start from where the real robot says it is (at rest, disengaged); or why not.

        Refused for a position outside the profile's limits: the limiter could only jump it
        back inside. Called by the controller's RobotSync on the pipeline's thread.
        """
        q = np.asarray(q, dtype=float)
        limiter = self.safety.limiter
        outside = [j.name for j, value, lo, hi in zip(self.profile.arm.joints, q, limiter.lower, limiter.upper, strict=True)
                   if not lo - 1e-9 <= value <= hi + 1e-9]
        if outside:
            return (f"the robot's {', '.join(outside)} is outside the profile's limits (with margin): "
                    "move it inside them with its own controls")
        self.q, self.v = q.copy(), np.zeros_like(q)
        limiter.forget_target()
        self.collision.invalidate()
        self._q_ik = None
        self.homing = False
        return None

    def go_home(self) -> None:
        """Drive to home at the caps, collision-checked, while disengaged (engaging cancels it)."""
        self.homing = not self.estopped
        self.safety.limiter.forget_target()  # home is a new target, not the hand's moving one

    # --- between samples ------------------------------------------------------------------------
    def _hand_velocity(self, t: float, position) -> None:
        prev = self._hand_prev
        self._hand_prev = (t, np.array(position))
        if prev is None or not 0.0 < t - prev[0] <= MAX_SAMPLE_GAP_S:
            self._hand_v = np.zeros(3)
            return
        # Smoothed: a difference of two noisy samples would carry the jitter forward, doubled.
        dt = t - prev[0]
        alpha = 1.0 - np.exp(-dt * 2 * np.pi * VELOCITY_CUTOFF_HZ)
        self._hand_v = self._hand_v + alpha * ((position - prev[1]) / dt - self._hand_v)

    def _hand_now(self, now: float) -> np.ndarray:
        """The hand position carried forward from the last sample at its measured velocity.

        A tracker at 90 Hz changes the target every 5–6 cycles; followed as steps, the
        acceleration caps turn each step into lag (34 ms measured on figure8). Carried forward
        for at most one sample gap, the target moves every cycle instead.
        """
        ahead = min(max(now - self._hand_at, 0.0), EXTRAPOLATE_MAX_S)
        return self.hand[0] + self._hand_v * ahead

    # --- one cycle -------------------------------------------------------------------------------
    def _take(self, sample: PoseSample, now: float) -> None:
        mapped = self.mapper.map(sample)
        verdict = self.guard.check(mapped)
        if verdict.kind is Kind.REJECT:
            return
        clean = verdict.sample
        if verdict.kind is Kind.JUMP:
            self.counters.jumps += 1
            self._release_for_hold("the tracker's clock restarted: engage again" if verdict.reason == CLOCK_RESET
                                   else "a jump in the tracked pose: engage again")
            self.filter.reset()
            self.hand, self._hand_prev, self._hand_v = None, None, np.zeros(3)
            return
        self.watchdog.feed(now)
        position, orientation = self.filter.filter(clean.t, clean.position, clean.orientation)
        self._hand_velocity(clean.t, position)
        self.hand = (position, orientation)
        self._hand_at = now
        self.grip = clean.grip
        was_engaged = self.clutch.engaged
        # The holds are not folded into `engage`: a hold that clears would then look like a
        # fresh press of a button held all along, and the arm would follow by itself.
        engage = clean.engage and self.operator_enabled
        allowed = not self.robot_hold and not self.estopped and self.pending_limits is None
        # Forward kinematics only when it binds: setting Baxter's 56 links costs ~30 µs a call.
        binds = self.clutch.binds_on(engage, allowed)
        tcp_p, tcp_q = self.kin.tcp_pose(self.q) if binds else (None, None)
        self.clutch.update(engage, position, orientation, tcp_p, tcp_q, allowed)
        if self.clutch.engaged and not was_engaged:
            # The guard is not reset here: its reference is already the sample that bound, and a
            # reset would let the very next sample skip the jump check (a 50 cm teleport was
            # followed that way).
            self.homing = False

    def step(self, sample: PoseSample | None, now: float) -> JointCommand:
        t0 = time.perf_counter()
        if sample is not None and sample is not self._last_sample:
            self._last_sample = sample
            self._take(sample, now)
        self._apply_holds(now)
        t1 = time.perf_counter()
        reason = self._hold_reason()
        gripper_command = None
        if reason:
            self.target, self._q_ik = None, None
            q_new, v_new, reason = self._home() if self.homing and not self.estopped else self._settle(reason)
            t2 = t1
        else:
            q_target, reason = self._ik_target(now)
            t2 = time.perf_counter()
            gripper_command = self.gripper.map(self.grip)
            q_new, v_new, blocked = self.safety.step(self.q, self.v, q_target, gripper_command.position,
                                                     self.gripper_out.position)
            # A gripper change held by the filter is not released (below), the arm's move is.
            reason = reason or blocked or self.safety.gripper_held
            if blocked:
                self._count_hold(now)
        self.q, self.v = q_new, v_new
        self._last_reason = reason
        t3 = time.perf_counter()
        self.counters.rejected = dict(self.guard.counts)
        self.times = StageTimes(t1 - t0, t2 - t1, t3 - t2, t3 - t0)
        if not reason:  # tracking, every gate open, the filter passed the arm and this opening
            self.gripper_out = gripper_command
        return JointCommand(now, q_new.copy(), self.clutch.engaged and not self.estopped, self.gripper_out, reason,
                            sample.received if sample is not None else None)

    def _apply_holds(self, now: float) -> None:
        """Every hold lets the clutch go (E-stop, the robot, the watchdog) before anything moves."""
        if (self.estopped or self._stop_unseen) and self.clutch.engaged:
            self._release_for_hold("E-stop")
        self._stop_unseen = False
        if self.robot_hold and self.clutch.engaged:
            self._release_for_hold(self.robot_hold)
        if self.clutch.engaged and self.watchdog.expired(now):
            self.counters.watchdog_trips += 1
            self._release_for_hold(f"no valid sample for {self.watchdog.timeout_s * 1000:.0f} ms: engage again")
        if self.pending_limits is not None:
            self._finish_pending_limits()

    def _hold_reason(self) -> str:
        """Why this cycle does not track, or "" when it does."""
        if self.estopped:
            return "E-stop"
        if self.robot_hold:
            return self.robot_hold
        if self.pending_limits is not None:
            return "new limits: braking to a stop before they apply"
        if not self.clutch.engaged:
            return self.clutch.released_by or "not engaged"
        return ""

    def _home(self):
        q_new, v_new, blocked = self.safety.step(self.q, self.v, self.kin.home, self.gripper_out.position)
        if not blocked and np.max(np.abs(q_new - self.kin.home)) < 1e-5 and np.max(np.abs(v_new)) < 1e-4:
            self.homing = False
        return q_new, v_new, f"homing: {blocked}" if blocked else "homing"

    def _settle(self, reason: str):
        self.safety.limiter.forget_target()
        q_new, v_new = self.safety.settle(self.q, self.v)
        return q_new, v_new, reason

    def _ik_target(self, now: float):
        target_p, target_q = self.clutch.target(self._hand_now(now), self.hand[1])
        self.target = (target_p, target_q)  # read by the window for the ghost (one rebinding)
        # IK continues from its own last solution, not from the command: seeded from the
        # command, the target would inherit the arm's motion, and the feed-forward of the
        # target's velocity would feed the arm its own speed (a runaway, seen on Baxter).
        seed = self.q if self._q_ik is None else self._q_ik
        q_target = self.ik.track(seed, target_p, target_q)
        # Finite (IK clamps every joint into its limits, so only a NaN can get through): one
        # call, where np.isfinite(...).all() is two and a Python wrapper.
        if not math.isfinite(q_target.dot(q_target)):
            self._q_ik = self.q
            return self.q, "IK failed: holding"
        self._q_ik = q_target
        return q_target, ""

    def _count_hold(self, now: float) -> None:
        # One episode per stretch of holds: pressing against a plane alternates hold and
        # creep cycle by cycle, which is one hold to a person, not hundreds.
        if now - self._last_blocked_at > HOLD_EPISODE_GAP_S:
            self.counters.holds += 1
        self._last_blocked_at = now

    def close(self) -> None:
        self.world.close()
