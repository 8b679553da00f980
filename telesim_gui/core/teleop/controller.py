"""One teleoperation session: the pipeline in its thread, the pose source, the outputs, the
E-stop, and the read-only views the window observes (status, telemetry, the latest command).

The window never touches a stage: it posts typed commands (applied between two cycles on the
pipeline's thread) or trips the E-stop (which acts at once, from any thread).
"""

from __future__ import annotations

import time
from contextlib import ExitStack
from dataclasses import replace

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.gripper_output import GripperOutput
from telesim_gui.core.devices.pose_source import LatestValue, PoseSource
from telesim_gui.core.devices.robot_output import RobotOutput
from telesim_gui.core.devices.virtual_controller import VirtualController
from telesim_gui.core.events import Emitter
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.motion.pipeline import PipelineSettings
from telesim_gui.core.rig.build import build_pipeline, open_rig
from telesim_gui.core.rig.plan import RigPlan
from telesim_gui.core.task.task_twin import TaskTwin
from telesim_gui.core.teleop.assist_link import AssistLink
from telesim_gui.core.teleop.commands import (
    ApplyLimits,
    CalibrateOrigin,
    GoHome,
    ResetEStop,
    SetAssistance,
    SetEngaged,
    SourceChanged,
    SwapOutputs,
)
from telesim_gui.core.teleop.device_links import DeviceLinks
from telesim_gui.core.teleop.dispatch import handle, submit
from telesim_gui.core.teleop.estop import EStopLatch
from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.core.teleop.live_recording import RecordingStatus
from telesim_gui.core.teleop.pending import Pending
from telesim_gui.core.teleop.recording_link import RecordingLink
from telesim_gui.core.teleop.status import (
    SAFETY,
    LimitsResult,
    PipelineStatus,
    StatusFigures,
    edited_part,
    pipeline_status,
)
from telesim_gui.core.teleop.telemetry import Telemetry

__all__ = ["LimitsResult", "PipelineStatus", "TeleopController"]

class TeleopController:
    def __init__(self, loaded: LoadedProfile, settings: PipelineSettings | None = None, estop_shared=None,
                 estop_seen: int | None = None):
        """`estop_shared`: the window's trip counter in shared memory (the pipeline's process);
        `estop_seen`: its value when the process was spawned (a trip before this runs counts)."""
        self.loaded = loaded
        # With a window, nothing moves until the experimenter engages there, whatever the device,
        # and every hold, stop or loss closes that gate again (one rule for restart): windowed.
        plan = RigPlan(rate_hz=(settings or PipelineSettings()).rate_hz, source=None, windowed=True)
        self._parts = stack = ExitStack()
        # The task's physics follows every released command: cubes fall, stack and are carried in
        # the twin, and the detector logs picks, places and towers from them.
        self.task = TaskTwin(loaded)
        stack.callback(self.task.close)
        self.pipeline = build_pipeline(loaded, plan, stack, settings)
        self.pipeline.on_limits = self._limits_done
        home_p, home_q = self.home_tcp = self.pipeline.kin.tcp_pose(self.pipeline.kin.home)
        self.virtual = VirtualController(home_p, home_q)
        self.source: PoseSource = self.virtual
        self.rig = open_rig(loaded, plan, stack, engine=self.pipeline, source=self.virtual,
                            gate=lambda: not self.estop.latched, release=self._release)
        self.feed, self.runner = self.rig.feed, self.rig.runner
        self.runner.handle_command = self._handle
        self.robot_spec, self.gripper_spec, self.source_spec = "twin", "sim", "virtual"
        self.recordings = RecordingLink(self)
        self.devices = DeviceLinks(self)
        self.assist = AssistLink(self)  # the twin's help: core/teleop/assist_link.py
        self.estop = EStopLatch(estop_shared, estop_seen)
        self.estop.on_trip(self.pipeline.estop)
        self.estop.on_trip(self._close_gate)
        self.estop.on_trip(lambda: self.robot_output.stop())
        self.estop.on_trip(lambda: self.gripper_output.stop())
        self.telemetry = Telemetry(self.pipeline.settings.rate_hz)
        self.latest: LatestValue[JointCommand] = LatestValue()
        self.limits_applied: Emitter[LimitsResult] = Emitter()  # emitted on the pipeline's thread
        self.limits = LimitsModel(loaded.profile, lambda profile: self.post(ApplyLimits(profile)))
        self._on_command = self._command_handlers()
        self.figures = StatusFigures()
        self._last_received: float | None = None
        self._task_seen = self._assist_seen = 0

    @property
    def robot_output(self) -> RobotOutput:
        return self.feed.robot

    @property
    def gripper_output(self) -> GripperOutput:
        return self.feed.gripper

    @property
    def sync(self):
        return self.feed.sync

    # --- life --------------------------------------------------------------------------------
    def start(self) -> None:
        """The loop starts (the rig has connected the virtual controller and the outputs)."""
        self.runner.start()

    def stop(self) -> None:
        """The loop stops, the recording closes, then the rig unwinds: every output stopped, the
        source, the outputs, the twin and the task closed."""
        self.runner.stop()
        self.stop_recording()
        self.assist.close()
        self._parts.close()

    # --- from the window ---------------------------------------------------------------------
    def handle(self, request):
        """Apply a typed request (core/teleop/requests.py): its value, or ValueError."""
        return handle(self, request)

    def submit(self, request) -> Pending:
        """The same as TeleopClient.submit, answered at once."""
        return submit(self, request)

    def post(self, command):
        if isinstance(command, ApplyLimits):
            self._post_limits(command.profile)
            return None
        if isinstance(command, SetAssistance):
            return self.assist.set(command.settings)  # built here, swapped in on the loop; or ValueError
        self.runner.post(command)
        return None

    def _close_gate(self) -> None:
        # A bool store: the pipeline reads it between cycles; the clutch it releases in step().
        self.pipeline.operator_enabled = False

    def set_engaged(self, on: bool) -> None:
        if on and self.estop.latched:
            raise ValueError("the E-stop is latched: reset it before engaging")
        if self.source is self.virtual:
            self.virtual.set_engage(on)
        self.post(SetEngaged(on))

    def trip_estop(self, reason: str = "E-stop pressed") -> None:
        self.estop.trip(reason)

    @property
    def estop_latched(self) -> bool:
        return self.estop.latched

    def reset_estop(self, seq: int | None = None) -> Pending:
        """Un-latch (the arm stays still until engaged again). With `seq` (the window's trip count
        when it asked), refused if the window tripped again since. Answered at once."""
        if not self.estop.reset(seq):
            return Pending.failed("the E-stop was pressed again: it stays latched")
        self.post(ResetEStop())
        return Pending.resolved()

    # --- devices (core/teleop/device_links.py) ----------------------------------------------------
    def set_source(self, source: PoseSource) -> None:
        """Swap the pose source; the clutch lets go and the engage gate closes."""
        self.devices.set_source(source)

    def use_source(self, spec: str, allow_real_robot: bool = False) -> None:
        """Drive from `spec`: "virtual", "udp://HOST:PORT?id=ID", "script:NAME" or "autopilot".

        ValueError with a message for people if it cannot be opened; the virtual controller
        drives meanwhile (the pipeline always has a source). The autopilot moves the arm by
        itself: with a real robot connected, only if `allow_real_robot` (the window asks).
        """
        self.devices.use_source(spec, allow_real_robot)

    def use_output(self, spec: str) -> None:
        """Send the arm's commands to `spec` ("twin", "ros://HOST:PORT?…", "ur-rtde://HOST").

        ValueError with a message for people if it cannot be built or connected; the current
        output stays meanwhile. A real robot gets nothing until it has reported its joints.
        """
        self.devices.swap("output", spec)

    def use_gripper(self, spec: str) -> None:
        """Send gripper commands to `spec` ("sim", "t42:PORT", "t42:auto", "ros://HOST:PORT")."""
        self.devices.swap("gripper", spec)

    def reconnect(self, devices: dict[str, str]) -> list[str]:
        """After a restart: the devices that were connected, connected again; the problems."""
        return self.devices.reconnect(devices)

    # --- recording (core/teleop/recording_link.py) --------------------------------------------
    @property
    def recording(self):
        return self.recordings.recording

    def start_recording(self, path: str, metadata: dict | None = None) -> str:
        return self.recordings.start(path, metadata)

    def stop_recording(self) -> str:
        return self.recordings.stop()

    def record_study_event(self, event, t: float | None = None) -> None:
        self.recordings.event(event, t)

    def recording_status(self) -> RecordingStatus:
        return self.recordings.status()

    def reset_cubes(self) -> None:
        """Cubes back on the triangle (done before the next cycle's physics)."""
        self.task.reset_cubes()

    def cube_poses(self) -> dict:
        return self.task.cube_poses()

    def finger_stop(self) -> float | None:
        return self.task.finger_stop()

    def take_task_events(self) -> list:
        """The events the twin detected since the last call (the window logs them)."""
        self._task_seen, events = self.task.events_since(self._task_seen)
        return events

    def take_assist_events(self) -> list:
        """The twin's assist_start / assist_end since the last call (the window logs them)."""
        self._assist_seen, events = self.assist.events_since(self._assist_seen)
        return events

    @property
    def assist_state(self):
        """What the twin does for the operator now (an AssistState; mode direct when it does not)."""
        return self.assist.state

    # --- what the window reads (the same names on TeleopClient) ---------------------------------
    @property
    def source_is_virtual(self) -> bool:
        return self.source is self.virtual

    @property
    def source_name(self) -> str:
        return self.source.name

    def source_status(self):
        return self.source.status()

    @property
    def target(self):
        return self.pipeline.target

    @property
    def operator_enabled(self) -> bool:
        return self.pipeline.operator_enabled

    def cycle_times(self, last: int | None = None) -> list[float]:
        """Seconds inside step() per cycle, the newest `last` (all kept if None)."""
        return self.runner.cycle_s.newest(last).tolist()

    # --- on the pipeline's thread ------------------------------------------------------------
    def _handle(self, command) -> None:
        handler = self._on_command.get(type(command))
        if handler is not None:
            handler(command)

    def _command_handlers(self) -> dict:
        """What each loop command does, on the pipeline's thread, between two cycles."""
        pl = self.pipeline
        return {
            SetEngaged: lambda c: pl.set_operator_enabled(c.on),
            GoHome: lambda c: pl.go_home(),
            ResetEStop: lambda c: self._reset_on_loop(),
            ApplyLimits: lambda c: self._apply_limits_on_loop(c.profile),
            SourceChanged: lambda c: (self.assist.source_changed(), pl.forget_source()),
            SwapOutputs: self.devices.apply_swap,
            CalibrateOrigin: lambda c: self._calibrate_origin(),
            **self.assist.handlers(),
        }

    def _reset_on_loop(self) -> None:
        if self.estop.latched:  # pressed again before this ran: stay latched
            return
        self.pipeline.reset_estop()
        self.robot_output.resume()
        self.gripper_output.resume()
        if self.estop.latched:  # tripped while resuming: its stops must stand
            self.estop.trip(self.estop.reason or "E-stop")

    def _apply_limits_on_loop(self, profile) -> None:
        why = self.pipeline.request_limits(profile)
        if why != "pending":
            self._limits_done(profile, why)

    def _calibrate_origin(self) -> None:
        pl = self.pipeline
        pl.clutch.release("origin re-centred: engage again")
        self.virtual.set_pose(*pl.kin.tcp_pose(pl.q))

    def _post_limits(self, profile) -> None:
        """Live limits are checked against the robot's model (URDF limits and caps) as the limits
        dialog checks them, here on the caller's thread — never on the loop's — then applied."""
        from telesim_gui.core.config.checks import check_against_model

        try:
            _, problems = check_against_model(profile, self.loaded.path, "edit")
        except Exception as exc:  # noqa: BLE001 - a model that no longer reads refuses the edit
            problems = [f"the robot's model cannot be read ({exc})"]
        if problems:
            message = "not applied: " + "; ".join(
                f"{p.field}: {p.message}" if hasattr(p, "field") else str(p) for p in problems)
            running = self.pipeline.profile
            part = edited_part(running.model_dump(mode="python"), profile.model_dump(mode="python"))
            self.limits_applied.emit(LimitsResult(False, message, running, part))
            return
        self.runner.post(ApplyLimits(profile))

    def _limits_done(self, profile, why: str | None) -> None:
        """On the pipeline's thread: the limits applied (why None) or refused."""
        if why is None:
            self.loaded = replace(self.loaded, profile=profile)
            self.gripper_output.apply_settings(profile.gripper)
        # The pipeline refuses only joint limits a joint is outside of: the safety's to show.
        self.limits_applied.emit(LimitsResult(why is None, why or "limits applied to the running pipeline",
                                              self.pipeline.profile, SAFETY))

    def _release(self, cmd: JointCommand) -> None:
        self.latest.set(cmd)
        self.task.follow(cmd)
        self.assist.cycle()
        # Latency is the sample's, counted once: for the command that first answered it (later
        # commands reuse the same sample until the next arrives; their age is not latency).
        fresh = cmd.sample_received is not None and cmd.sample_received != self._last_received
        self._last_received = cmd.sample_received
        latency = (time.monotonic() - cmd.sample_received) * 1000 if fresh else np.nan
        load = self.gripper_output.status().load_pct
        self.telemetry.record(cmd.t, latency, self.pipeline.ik.position_error * 1000 if cmd.engaged else np.nan,
                              np.nan if load is None else load)
        recording = self.recording
        if recording is not None:  # the E-stop's holds are recorded too
            recording.cycle(cmd, self.runner.source.latest(), self.pipeline, self.feed, self.task)
            self.assist.record(recording, cmd.t)
        if self.estop.latched:
            # The gate: nothing reaches a robot while latched, in flight or not. The window's
            # trip is read from shared memory here, so the loop acts on it even before the
            # E-stop thread has run.
            self.estop.sync()
            self.feed.follow_stopped(cmd)
            return
        self.feed(cmd)

    # --- for the window to read ----------------------------------------------------------------
    def status(self) -> PipelineStatus:
        return pipeline_status(self)
