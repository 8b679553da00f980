"""Where a session meets its recorder: one pipeline cycle, a study event, the task's cubes.

These run on the pipeline's thread, between two cycles, so they only pick out values and hand
them to `SessionRecorder.record()` (a queue put); encoding and disk I/O happen on its thread.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.messages.timing import StageTimes
from telesim_gui.core.recording.channels import (
    ASSIST_STATE,
    COMMAND,
    CUBES,
    GRIPPER_STATE,
    LOG,
    LOG_INFO,
    LOG_WARNING,
    ROBOT_STATE,
    SAMPLE,
    STUDY_EVENT,
    TARGET,
    TIMING,
    AssistValue,
    CommandValue,
    CubePoses,
    CycleTiming,
    GripperState,
    LogLine,
    RobotState,
    TargetPose,
)
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.study.records import StudyEvent


class PipelineView(Protocol):
    """What the taps read of a MotionPipeline after its cycle. The recording sits below motion
    (it is the file format the devices' replay reads too), so it names only what it reads."""

    profile: Any  # RobotProfile: the joint names
    target: tuple | None  # (position, orientation) the cycle aimed at
    times: StageTimes


class PipelineTap:
    """Records one cycle: a sample the first cycle it is seen, the target, the command, the
    timing, and the hold reason when it changes. `every`: keep every n-th cycle's target,
    command and timing (1: all of them); samples and hold changes are never thinned."""

    def __init__(self, recorder: SessionRecorder, joint_names: Sequence[str], every: int = 1) -> None:
        self.recorder = recorder
        self.joint_names = tuple(joint_names)
        self.every = max(int(every), 1)
        self._cycle = 0
        self._last_sample: PoseSample | None = None
        self._last_target: tuple | None = None
        self._last_reason: str | None = None

    def cycle(self, cmd: JointCommand, sample: PoseSample | None, target: tuple | None,
              times: StageTimes) -> None:
        record, t = self.recorder.record, cmd.t
        if sample is not None and sample is not self._last_sample:
            self._last_sample = sample
            record(SAMPLE, t, sample)
        if cmd.hold_reason != self._last_reason:
            self._last_reason = cmd.hold_reason
            level = LOG_WARNING if cmd.hold_reason else LOG_INFO
            record(LOG, t, LogLine(t, level, "pipeline", cmd.hold_reason))
        thin = self._cycle % self.every != 0
        self._cycle += 1
        if thin:
            return
        if target is not None and target is not self._last_target:
            self._last_target = target
            # Copied: the recorder reads them later, on its own thread.
            record(TARGET, t, TargetPose(t, target[0].copy(), target[1].copy()))
        record(COMMAND, t, CommandValue(cmd, self.joint_names))
        record(TIMING, t, CycleTiming(t, times.total, times.input, times.ik, times.safety))


KEEP_EVERY = 20  # cycles: a value that has not changed is recorded again this often (25 Hz at 500 Hz;
# a multiple of the gripper's 10, so both come as often)


class DeviceTap:
    """What the outputs report: the robot's joints each cycle they change, the gripper's
    position and load when they change (looked at every `gripper_every` cycles), and both again
    every `keep_every` cycles when they have not: a robot at rest must be seen at rest. (Only
    changes were kept once, and a window recording of a still arm held one robot and one gripper
    value for minutes: the replay's TCP-error plot had nothing to draw.)"""

    def __init__(self, recorder: SessionRecorder, joint_names: Sequence[str], gripper_every: int = 10,
                 keep_every: int = KEEP_EVERY) -> None:
        self.recorder = recorder
        self.joint_names = tuple(joint_names)
        self.gripper_every = max(int(gripper_every), 1)
        self.keep_every = max(int(keep_every), self.gripper_every)
        self._cycle = 0
        self._last_q = None
        self._q_at = self._gripper_at = 0
        self._last_gripper: tuple | None = None

    def cycle(self, t: float, robot, gripper) -> None:
        k = self._cycle
        self._cycle += 1
        q = robot.reported_joints()
        if q is not None and (self._last_q is None or k - self._q_at >= self.keep_every
                              or not np.array_equal(q, self._last_q)):
            self._last_q, self._q_at = q, k
            self.recorder.record(ROBOT_STATE, t, RobotState(t, self.joint_names, np.array(q, float), robot.name))
        if k % self.gripper_every:
            return
        status = gripper.status()
        now = (status.state, status.position, status.load_pct)
        if now != self._last_gripper or k - self._gripper_at >= self.keep_every:
            self._last_gripper, self._gripper_at = now, k
            self.recorder.record(GRIPPER_STATE, t, GripperState(t, *now, gripper.name))


class AssistTap:
    """The twin's help, `/assist/state`: every cycle while a mode other than direct is set (the
    weight and the confidence change with every operator sample), and in direct once, when the
    recording starts or the mode becomes direct, so the file says the mode without 500 copies of
    nothing a second."""

    def __init__(self, recorder: SessionRecorder) -> None:
        self.recorder = recorder
        self._last = None

    def cycle(self, t: float, state) -> None:
        """`state`: an AssistState (core/task/assist/assisted_source.py), read once per cycle."""
        if state.mode == "direct" and state is self._last:
            return
        self._last = state
        self.recorder.record(ASSIST_STATE, t, AssistValue(t, state.mode, bool(state.active), state.goal,
                                                          float(state.confidence), float(state.weight),
                                                          state.phase, state.note, float(state.t)))


def runner_sink(recorder: SessionRecorder, pipeline: PipelineView,
                latest_sample: Callable[[], PoseSample | None], feed=None) -> Callable[[JointCommand], None]:
    """A PipelineRunner sink: `latest_sample` is asked each cycle (the runner's source may be
    swapped while it runs, so pass `lambda: runner.source.latest()`); `feed` (a RobotFeed): its
    robot's and gripper's reported state are recorded too."""
    tap = PipelineTap(recorder, pipeline.profile.arm.joint_names)
    devices = DeviceTap(recorder, pipeline.profile.arm.joint_names)

    def sink(cmd: JointCommand) -> None:
        tap.cycle(cmd, latest_sample(), pipeline.target, pipeline.times)
        if feed is not None:
            devices.cycle(cmd.t, feed.robot, feed.gripper)

    return sink


class TaskTap:
    """For the headless task run: a thinned PipelineTap plus the cubes every `cube_every` cycles."""

    def __init__(self, recorder: SessionRecorder, joint_names: Sequence[str], every: int = 10,
                 cube_every: int = 50) -> None:
        self.recorder = recorder
        self.pipeline_tap = PipelineTap(recorder, joint_names, every)
        self.cube_every = max(int(cube_every), 1)
        self._cycle = 0

    def __call__(self, cmd: JointCommand, sample: PoseSample | None, pipeline: PipelineView, task) -> None:
        self.pipeline_tap.cycle(cmd, sample, pipeline.target, pipeline.times)
        if self._cycle % self.cube_every == 0:
            record_cubes(self.recorder, cmd.t, task.cube_poses())
        self._cycle += 1


def record_cubes(recorder: SessionRecorder, t: float, poses: dict) -> None:
    """`poses`: cube:NAME -> (position, orientation), as TaskTwin.cube_poses() gives them."""
    recorder.record(CUBES, t, CubePoses(t, {name: (tuple(p), tuple(q)) for name, (p, q) in poses.items()}))


def record_study_event(recorder: SessionRecorder, t: float, event: StudyEvent) -> None:
    """The event, and a note also as a log line (Foxglove's log panel shows it in place)."""
    recorder.record(STUDY_EVENT, t, event)
    if event.event == "note" and event.note:
        recorder.record(LOG, t, LogLine(t, LOG_INFO, "study", event.note))
