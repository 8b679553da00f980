"""One teleoperation session: the pipeline in its thread, the pose source, the outputs, the
E-stop, and the read-only views the window observes (status, telemetry, the latest command).

The window never touches a stage: it posts typed commands (applied between two cycles on the
pipeline's thread) or trips the E-stop (which acts at once, from any thread).
"""

from __future__ import annotations

import itertools
import threading
import time
from dataclasses import dataclass, field, replace

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.gripper_output import GripperOutput, SimGripper
from telesim_gui.core.devices.pose_source import LatestValue, PoseSource
from telesim_gui.core.devices.robot_output import RobotOutput, SimRobotOutput
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.devices.virtual_controller import VirtualController
from telesim_gui.core.events import Emitter
from telesim_gui.core.motion.command import JointCommand
from telesim_gui.core.motion.pipeline import MotionPipeline, PipelineSettings
from telesim_gui.core.motion.runner import PipelineRunner
from telesim_gui.core.task.task_twin import TaskTwin
from telesim_gui.core.teleop.commands import (
    ApplyLimits,
    CalibrateOrigin,
    GoHome,
    ResetEStop,
    SetEngaged,
    SourceChanged,
    SwapOutputs,
)
from telesim_gui.core.teleop.estop import EStopLatch
from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.core.teleop.live_recording import LiveRecording, RecordingStatus
from telesim_gui.core.teleop.robot_feed import RobotFeed
from telesim_gui.core.teleop.telemetry import Telemetry

FIGURES_EVERY_S = 0.25  # how often status() recomputes its percentiles


@dataclass(frozen=True)
class PipelineStatus:
    running: bool = False
    rate_hz: float = 0.0
    cycle_p99_ms: float = float("nan")
    latency_p50_ms: float = float("nan")
    latency_p99_ms: float = float("nan")
    engaged: bool = False
    estopped: bool = False
    homing: bool = False
    hold_reason: str = ""
    holds: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    watchdog: str = "waiting"  # waiting | ok | tripped
    watchdog_trips: int = 0
    overruns: int = 0
    error: str | None = None
    cycles: int = 0
    scheduling: str = ""  # how the loop's thread is scheduled (real-time or why not)


@dataclass(frozen=True)
class LimitsResult:
    applied: bool
    message: str
    running: object = None  # the RobotProfile the pipeline runs after judging (to revert to)


class TeleopController:
    def __init__(self, loaded: LoadedProfile, settings: PipelineSettings | None = None):
        self.loaded = loaded
        self.pipeline = MotionPipeline(loaded, settings)
        # With a window, nothing moves until the experimenter engages there, whatever the device.
        self.pipeline.operator_enabled = False
        home_p, home_q = self.home_tcp = self.pipeline.kin.tcp_pose(self.pipeline.kin.home)
        self.virtual = VirtualController(home_p, home_q)
        self.source: PoseSource = self.virtual
        self.feed = RobotFeed(self.pipeline, SimRobotOutput(loaded.profile.dof, self.pipeline.kin.home),
                              SimGripper(loaded.profile.gripper))
        self.robot_spec, self.gripper_spec = "twin", "sim"
        self.recording: LiveRecording | None = None
        self._last_recording_summary = ""
        self.estop = EStopLatch()
        self.estop.on_trip(self.pipeline.estop)
        self.estop.on_trip(lambda: self.robot_output.stop())
        self.estop.on_trip(lambda: self.gripper_output.stop())
        self.telemetry = Telemetry(self.pipeline.settings.rate_hz)
        self.latest: LatestValue[JointCommand] = LatestValue()
        self.limits_applied: Emitter[LimitsResult] = Emitter()  # emitted on the pipeline's thread
        self.limits = LimitsModel(loaded.profile, lambda profile: self.post(ApplyLimits(profile)))
        # The task's physics follows every released command: cubes fall, stack and are carried in
        # the twin, and the detector logs picks, places and towers from them.
        self.task = TaskTwin(loaded)
        self.runner = PipelineRunner(self.pipeline, self.source, sinks=[self._release])
        self.runner.handle_command = self._handle
        self._rate_mark: tuple[float, int] | None = None
        self._rate = 0.0
        self._figures_at = -np.inf
        self._last_received: float | None = None
        self._figures = (float("nan"),) * 3
        self._task_seen = 0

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
        self.source.connect()
        self.robot_output.connect()
        self.gripper_output.connect()
        self.runner.start()

    def stop(self) -> None:
        self.runner.stop()
        self.stop_recording()
        for device in (self.source, self.virtual, self.robot_output, self.gripper_output):
            device.close()
        self.pipeline.close()
        self.task.close()

    # --- from the window ---------------------------------------------------------------------
    def post(self, command) -> None:
        self.runner.post(command)

    def set_engaged(self, on: bool) -> None:
        if self.source is self.virtual:
            self.virtual.set_engage(on)
        self.post(SetEngaged(on))

    def trip_estop(self, reason: str = "E-stop pressed") -> None:
        self.estop.trip(reason)

    def reset_estop(self) -> None:
        self.estop.reset()
        self.post(ResetEStop())

    def set_source(self, source: PoseSource) -> None:
        """Swap the pose source; the clutch lets go and the engage gate closes."""
        old = self.source
        source.connect()
        self.source = self.runner.source = source
        self.post(SourceChanged())
        self.post(SetEngaged(False))  # the experimenter engages the new device deliberately
        if old is not self.virtual:
            old.close()

    def use_output(self, spec: str) -> None:
        """Send the arm's commands to `spec` ("twin", "ros://HOST:PORT?…", "ur-rtde://HOST").

        ValueError with a message for people if it cannot be built or connected; the current
        output stays meanwhile. A real robot gets nothing until it has reported its joints.
        """
        self._swap("output", spec)

    def use_gripper(self, spec: str) -> None:
        """Send gripper commands to `spec` ("sim", "t42:PORT", "t42:auto", "ros://HOST:PORT")."""
        self._swap("gripper", spec)

    def _swap(self, kind: str, spec: str) -> None:
        from telesim_gui.core.devices.registry import open_driver

        if self.estop.latched:
            raise ValueError("reset the E-stop first: connecting a device must not be a way around it")
        device = open_driver(kind, spec.strip(), DriverContext(self.loaded.profile, self.home_tcp))
        try:
            device.connect()
        except Exception as exc:  # a device that cannot open (port in use, host down)
            device.close()
            raise ValueError(device.status().last_error or f"{spec}: {exc}") from exc
        if kind == "output":
            self.post(SwapOutputs(robot=device, robot_spec=spec))
        else:
            self.post(SwapOutputs(gripper=device, gripper_spec=spec))

    # --- recording ---------------------------------------------------------------------------------
    def start_recording(self, path: str, metadata: dict | None = None) -> str:
        """Record the session to `path` (an MCAP file; its folder is made). Ends a recording
        already running first. ValueError if the file cannot be created."""
        self.stop_recording()
        meta = {"robot": self.loaded.label, "source": self.source.name, "output": self.robot_spec,
                "gripper": self.gripper_spec, **{k: str(v) for k, v in (metadata or {}).items()}}
        try:
            self.recording = LiveRecording(path, meta, self.loaded.profile.arm.joint_names)
        except OSError as exc:
            raise ValueError(f"{path}: cannot be written ({exc.strerror or exc})") from None
        return str(self.recording.path)

    def stop_recording(self) -> str:
        """End the recording (its file complete and readable); its summary, or "" if none ran."""
        recording, self.recording = self.recording, None
        if recording is None:
            return ""
        time.sleep(0.01)  # a cycle in flight still holding it finishes first (≥ 5 cycles)
        self._last_recording_summary = recording.close()
        return self._last_recording_summary

    def record_study_event(self, event) -> None:
        """A study event the window logged, into the recording at the pipeline's time."""
        recording = self.recording
        if recording is not None:
            recording.event(self.runner.now(), event)

    def recording_status(self) -> RecordingStatus:
        recording = self.recording
        if recording is None:
            return RecordingStatus(last_summary=self._last_recording_summary)
        return recording.status()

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

    def use_source(self, spec: str) -> None:
        """Drive from `spec`: "virtual", "udp://HOST:PORT?id=ID", "script:NAME" or "autopilot".

        ValueError with a message for people if it cannot be opened; the virtual controller
        drives meanwhile (the pipeline always has a source).
        """
        if spec == "virtual":
            if self.source is not self.virtual:
                self.set_source(self.virtual)
            return
        if spec == "autopilot":
            from telesim_gui.core.task.autopilot_source import AutopilotSource

            pl = self.pipeline
            source = AutopilotSource(self.loaded, self.task, lambda: pl.q,
                                     allowed=lambda: pl.operator_enabled and not pl.estopped,
                                     bound=lambda: pl.clutch.engaged)
        else:
            source = open_source(spec, self.loaded.profile, self.home_tcp)  # ValueError: not a source
        if self.source is not self.virtual:
            # Let the old device go first: reopening the same port must not find it held by us.
            self.set_source(self.virtual)
        try:
            self.set_source(source)
        except Exception as exc:  # a device that cannot open (port in use, no such device)
            source.close()
            raise ValueError(source.status().last_error or str(exc)) from exc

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
        times = list(self.runner.cycle_s)
        return times if last is None else times[-last:]

    # --- on the pipeline's thread ------------------------------------------------------------
    def _handle(self, command) -> None:
        pl = self.pipeline
        if isinstance(command, SetEngaged):
            pl.set_operator_enabled(command.on)
        elif isinstance(command, GoHome):
            pl.go_home()
        elif isinstance(command, ResetEStop):
            if not self.estop.latched:  # pressed again before this ran: stay latched
                pl.reset_estop()
                self.robot_output.resume()
                self.gripper_output.resume()
        elif isinstance(command, ApplyLimits):
            why = pl.apply_limits(command.profile)
            if why is None:
                self.loaded = replace(self.loaded, profile=command.profile)
                self.gripper_output.apply_settings(command.profile.gripper)
            self.limits_applied.emit(LimitsResult(why is None, why or "limits applied to the running pipeline",
                                                  pl.profile))
        elif isinstance(command, SourceChanged):
            pl.forget_source()
        elif isinstance(command, SwapOutputs):
            self._apply_swap(command)
        elif isinstance(command, CalibrateOrigin):
            pl.clutch.release("origin re-centred: engage again")
            self.virtual.set_pose(*pl.kin.tcp_pose(pl.q))

    def _apply_swap(self, command: SwapOutputs) -> None:
        old = []
        if command.robot is not None:
            old.append(self.robot_output)
            self.feed.set_robot(command.robot)
            self.robot_spec = command.robot_spec
            self.pipeline.set_operator_enabled(False)  # a new robot is engaged deliberately
        if command.gripper is not None:
            old.append(self.gripper_output)
            self.feed.gripper, self.gripper_spec = command.gripper, command.gripper_spec
        # Closing joins the driver's threads: not on the 500 Hz loop's time.
        threading.Thread(target=lambda: [d.close() for d in old], name="close-old-outputs", daemon=True).start()

    def _release(self, cmd: JointCommand) -> None:
        self.latest.set(cmd)
        self.task.follow(cmd)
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
        if self.estop.latched:
            return  # the gate: nothing reaches a robot while latched, in flight or not
        self.feed(cmd)

    # --- for the window to read ----------------------------------------------------------------
    def status(self) -> PipelineStatus:
        pl, runner = self.pipeline, self.runner
        now, cycles = time.monotonic(), runner.cycles
        if self._rate_mark is not None and now - self._rate_mark[0] > 0.2:
            self._rate = (cycles - self._rate_mark[1]) / (now - self._rate_mark[0])
            self._rate_mark = (now, cycles)
        elif self._rate_mark is None:
            self._rate_mark = (now, cycles)
        if now - self._figures_at > FIGURES_EVERY_S:
            # The newest few, read from the right end, a few times a second: this runs in the
            # pipeline's process, and every millisecond here is interpreter lock the loop waits on.
            cycles_ms = np.fromiter(itertools.islice(reversed(runner.cycle_s), 1000), float) * 1000
            latency_ms = np.fromiter(itertools.islice(reversed(runner.latency_s), 200), float) * 1000
            self._figures = (float(np.percentile(cycles_ms, 99)) if len(cycles_ms) else float("nan"),
                             float(np.percentile(latency_ms, 50)) if len(latency_ms) else float("nan"),
                             float(np.percentile(latency_ms, 99)) if len(latency_ms) else float("nan"))
            self._figures_at = now
        cycle_p99, latency_p50, latency_p99 = self._figures
        last = self.latest.get()
        watchdog = ("waiting" if pl.watchdog.last_valid is None
                    else "tripped" if "no valid sample" in pl.clutch.released_by else "ok")
        return PipelineStatus(
            running=runner.started_at is not None and runner.stopped_at is None,
            rate_hz=self._rate,
            cycle_p99_ms=cycle_p99, latency_p50_ms=latency_p50, latency_p99_ms=latency_p99,
            engaged=bool(last and last.engaged), estopped=self.estop.latched, homing=pl.homing,
            hold_reason=last.hold_reason if last else "", holds=pl.counters.holds,
            rejected=dict(pl.counters.rejected), watchdog=watchdog, watchdog_trips=pl.counters.watchdog_trips,
            overruns=runner.overruns, error=runner.error, cycles=runner.cycles,
            scheduling=runner.scheduling)
