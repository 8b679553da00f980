"""The window's handle on the pipeline's process. Nothing here blocks the window's thread.

- Requests are typed (core/teleop/requests.py); `submit` queues one and returns a Pending whose
  callbacks run in poll(). A sender thread writes them to the pipe, so a process that hangs and
  stops reading can fill the pipe without freezing the window; a receiver thread reads snapshots
  and replies into a queue that poll() drains (~60 Hz, on the window's thread).
- The E-stop has a path of its own (trip_estop): a shared trip counter the loop reads every cycle
  and a byte on a dedicated pipe that wakes the process's E-stop thread. It works while a request
  hangs, while the process starts, and after it died (then only the window can be told).
- `health` says whether the process runs, hangs (no snapshot for HUNG_S) or died; either of the
  last two latches the E-stop, and `restart()` starts a new process with the E-stop latched.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing as mp
import os
import queue
import threading
import time
from dataclasses import replace

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.gripper_output import GripperStatus
from telesim_gui.core.devices.pose_source import LatestValue, SourceStatus
from telesim_gui.core.devices.robot_output import OutputStatus
from telesim_gui.core.events import Emitter
from telesim_gui.core.teleop import requests as rq
from telesim_gui.core.teleop.client_views import EStopView, OutputView, SourceView, VirtualView
from telesim_gui.core.teleop.commands import ApplyLimits
from telesim_gui.core.teleop.host import serve
from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.core.teleop.live_recording import RecordingStatus
from telesim_gui.core.teleop.pending import Pending
from telesim_gui.core.teleop.snapshot import Snapshot
from telesim_gui.core.teleop.status import LimitsResult, PipelineStatus
from telesim_gui.core.teleop.telemetry import Telemetry

HUNG_S = 2.0  # no snapshot for this long from a running process: it hangs (they come at 60 Hz; a
# loaded 2-core machine has been seen to pause a process for over half a second)
GONE = "the pipeline's process stopped"


class TeleopClient:
    def __init__(self, loaded: LoadedProfile, ref: str | None = None):
        """`ref`: how the process finds the profile (a name, name:variant, or a file path)."""
        self.loaded = loaded
        self._ref = ref or (str(loaded.path) if loaded.origin == "file" else loaded.label)
        self._ctx = mp.get_context("spawn")
        self._estop_seq = self._ctx.RawValue("Q", 0)  # the window alone writes it
        self.snapshot: Snapshot | None = None
        self.latest: LatestValue = LatestValue()
        self.telemetry = Telemetry()
        self.estop = EStopView(self)
        self.limits_applied: Emitter[LimitsResult] = Emitter()
        self.limits = LimitsModel(loaded.profile, lambda profile: self.post(ApplyLimits(profile)))
        self.virtual = VirtualView(self)
        self.robot_output = OutputView(self, "robot")
        self.gripper_output = OutputView(self, "gripper")
        self.source = SourceView(self)
        self.error: str | None = None
        self.pid: int | None = None
        self.restarts = 0
        self.start_problems: list[str] = []  # devices a restart could not connect again
        self._ids = itertools.count(1)
        self._pending: dict[int, Pending] = {}
        self._process = self._conn = self._estop_conn = None
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._outbox: queue.SimpleQueue | None = None
        self._task_events: list = []  # detected in the process, not yet taken by the window
        self._assist_events: list = []  # the twin's assist starts and ends, not yet taken
        self._last_heard = 0.0
        self._dead = False
        self.stopping = False  # stop() was called: what fails from here on is the stop, not a fault
        self._hung = False
        self._start_latched, self._seq_at_start = False, 0

    # --- life --------------------------------------------------------------------------------
    def start(self, latched: str = "", devices: dict | None = None) -> None:
        self.stopping = False
        self._conn, child = self._ctx.Pipe()
        estop_child, self._estop_conn = self._ctx.Pipe(duplex=False)
        os.set_blocking(self._estop_conn.fileno(), False)  # a full pipe must not hold the window
        start = {"seen": self._estop_seq.value, "latched": latched, "devices": dict(devices or {})}
        self._process = self._ctx.Process(target=serve, args=(self._ref, child, estop_child, self._estop_seq, start),
                                          name="telesim-pipeline", daemon=True)
        self._process.start()
        child.close()
        estop_child.close()
        self._dead = self._hung = False
        self._start_latched, self._seq_at_start = bool(latched), start["seen"]
        self.error, self.pid, self.snapshot = None, None, None
        self._inbox, self._outbox = queue.SimpleQueue(), queue.SimpleQueue()
        threading.Thread(target=_receive, args=(self._conn, self._inbox), name="pipeline-receiver", daemon=True).start()
        threading.Thread(target=_deliver, args=(self._conn, self._outbox), name="pipeline-sender", daemon=True).start()

    def wait_ready(self, timeout: float) -> bool:
        """For tests, benchmarks and headless use (the window polls instead)."""
        end = time.monotonic() + timeout
        while self.pid is None and not self._dead and time.monotonic() < end:
            self.poll(wait=0.02)
        return self.pid is not None

    def stop(self, timeout: float = 5.0) -> None:
        if self._process is None:
            return
        self.stopping = True
        self._outbox.put(("stop",))
        self._outbox.put(None)  # the sender ends after the stop is written
        self._process.join(timeout)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(2.0)
        for end in (self._conn, self._estop_conn):
            with contextlib.suppress(OSError):
                end.close()
        self._process = None
        self._fail_pending(GONE)

    def restart(self) -> None:
        """A new pipeline process on the same profile, E-stop latched, window gate closed, the
        devices that were connected connected again; nothing moves until reset and engaged."""
        snap = self.snapshot
        devices = {} if snap is None else {"source": snap.source_spec, "output": snap.robot_spec,
                                           "gripper": snap.gripper_spec}
        if self._process is not None and self._process.is_alive():
            self._process.kill()
        self.stop(timeout=2.0)
        self.restarts += 1
        self.start(latched="the pipeline was restarted: check the robot, reset the E-stop and engage",
                   devices=devices)

    @property
    def health(self) -> str:
        """"starting", "running", "hung" or "dead" (as of the last poll)."""
        if self._dead:
            return "dead"
        if self.pid is None:
            return "starting"
        return "hung" if self._hung else "running"

    # --- messages ----------------------------------------------------------------------------
    def poll(self, wait: float = 0.0) -> None:
        """Take in everything the process sent (call on the window's thread, ~60 Hz)."""
        if self._process is None:
            return
        with contextlib.suppress(queue.Empty):
            self._take(self._inbox.get(timeout=wait) if wait > 0 else self._inbox.get_nowait())
            while True:
                self._take(self._inbox.get_nowait())
        self._check_health()

    def _check_health(self) -> None:
        if self._dead:
            return
        if not self._process.is_alive():
            self._died(self.error or f"{GONE} (exit code {self._process.exitcode})")
        elif self.pid is not None and time.monotonic() - self._last_heard > HUNG_S:
            if not self._hung:
                self._hung = True
                self.error = f"the pipeline's process has not answered for {HUNG_S:.0f} s"
                self.trip_estop("the pipeline's process hangs")
        elif self._hung:
            self._hung, self.error = False, None  # it answers again; the E-stop stays latched

    def _died(self, why: str) -> None:
        self._dead, self.error = True, why
        self.trip_estop(why)
        self._fail_pending(why)

    def _fail_pending(self, why: str) -> None:
        pending, self._pending = self._pending, {}
        for p in pending.values():
            p.finish(False, why)

    def _take(self, message) -> None:
        kind = message[0]
        self._last_heard = time.monotonic()
        if kind == "snapshot":
            snap: Snapshot = message[1]
            self.snapshot = snap
            if snap.command is not None:
                self.latest.set(snap.command)
            if len(snap.telemetry_t):
                self.telemetry.extend(snap.telemetry_t, snap.telemetry)
            self._task_events.extend(snap.task_events)
            self._assist_events.extend(snap.assist_events)
        elif kind == "reply":
            _, request_id, ok, value = message
            pending = self._pending.pop(request_id, None)
            if pending is not None:
                pending.finish(ok, value)
        elif kind == "limits":
            _, result, loaded = message
            if result.applied:
                self.loaded = replace(self.loaded, profile=loaded.profile)
            self.limits_applied.emit(result)
        elif kind == "ready":
            self.pid, self.start_problems = message[1], list(message[2])
        elif kind == "failed":
            self._died(message[1])
        elif kind == "gone":
            self._died(self.error or GONE)

    def submit(self, request) -> Pending:
        """Send a typed request; its answer comes as a Pending (callbacks in poll())."""
        if self._dead or self._process is None:
            return Pending.failed(self.error or GONE)
        request_id = next(self._ids)
        pending = self._pending[request_id] = Pending(self.poll)
        self._outbox.put(("request", request_id, request))
        return pending

    def _send(self, request) -> None:
        """Fire and forget (engage, nudges): nothing to tell if the process is gone."""
        if not self._dead and self._outbox is not None:
            self._outbox.put(("request", None, request))

    # --- the E-stop ---------------------------------------------------------------------------
    def trip_estop(self, reason: str = "E-stop pressed") -> float:
        """Never blocks, never raises. The loop sees the counter on its next cycle; the byte
        wakes the process's E-stop thread, which stops every output at once. Returns the
        time.monotonic() at which the trip took effect (the counter written)."""
        self._estop_seq.value += 1
        latched_at = time.monotonic()
        with contextlib.suppress(OSError, ValueError, AttributeError):  # gone, or full: the counter is enough
            self._estop_conn.send_bytes(b"!")
        return latched_at

    def reset_estop(self) -> Pending:
        """Un-latch once the process confirms (a press after this one keeps it latched)."""
        if self.health in ("dead", "hung"):
            return Pending.failed(self.error or GONE)
        return self.submit(rq.ResetEStop(self._estop_seq.value))

    @property
    def estop_latched(self) -> bool:
        """As the process last published it, or latched by a trip it has not yet acted on, or
        because it hangs or died; during a start, latched if it was tripped or restarted."""
        if self.health in ("dead", "hung"):
            return True
        snap = self.snapshot
        if snap is None:
            return self._start_latched or self._estop_seq.value != self._seq_at_start
        return snap.estopped or self._estop_seq.value > snap.estop_seen

    # --- requests by name, for the window's convenience -------------------------------------------
    def post(self, command) -> None:
        self._send(rq.Post(command))

    def set_engaged(self, on: bool) -> None:
        self._send(rq.SetEngaged(bool(on)))

    def reset_cubes(self) -> None:
        self._send(rq.ResetCubes())

    def record_study_event(self, event) -> None:
        self._send(rq.RecordStudyEvent(event))

    def cycle_times(self, last: int | None = None) -> list[float]:
        """The newest cycle times from the process. Waits: for benchmarks, never the window."""
        return self.submit(rq.CycleTimes(last)).wait(10.0)

    def cube_poses(self) -> dict:
        return dict(self.snapshot.cubes) if self.snapshot else {}

    def finger_stop(self) -> float | None:
        return self.snapshot.finger_stop if self.snapshot else None

    def take_task_events(self) -> list:
        """The events the twin detected since the last call (the window logs them)."""
        events, self._task_events = self._task_events, []
        return events

    def take_assist_events(self) -> list:
        """The twin's assist_start / assist_end since the last call (the window logs them)."""
        events, self._assist_events = self._assist_events, []
        return events

    @property
    def assist_state(self):
        """What the twin does for the operator, as last published (direct and idle until then,
        and once the process is gone: nothing assists a pipeline that is not running)."""
        if self.health in ("dead", "hung") or self.snapshot is None:
            return PipelineStatus().assist
        return self.snapshot.status.assist

    def recording_status(self) -> RecordingStatus:
        return self.snapshot.recording if self.snapshot else RecordingStatus()

    @property
    def robot_spec(self) -> str:
        return self.snapshot.robot_spec if self.snapshot else "twin"

    @property
    def gripper_spec(self) -> str:
        return self.snapshot.gripper_spec if self.snapshot else "sim"

    def status(self) -> PipelineStatus:
        if self.health in ("dead", "hung"):
            return PipelineStatus(error=self.error, estopped=True, hold_reason=f"E-stop: {self.error}")
        if self.snapshot is None:
            return PipelineStatus(estopped=self.estop_latched)
        st = self.snapshot.status
        if self._estop_seq.value > self.snapshot.estop_seen and not st.estopped:
            st = replace(st, estopped=True, engaged=False, hold_reason="E-stop")
        return st

    def output_status(self, kind: str):
        if self.health in ("dead", "hung"):
            blank = OutputStatus() if kind == "robot" else GripperStatus()
            return replace(blank, state="stopped", last_error=self.error or GONE)
        snap = self.snapshot
        if snap is None:
            return OutputStatus() if kind == "robot" else GripperStatus()
        return getattr(snap, f"{kind}_status")

    @property
    def source_is_virtual(self) -> bool:
        return self.snapshot.source_is_virtual if self.snapshot else True

    @property
    def source_name(self) -> str:
        return self.snapshot.source_name if self.snapshot else "virtual controller"

    def source_status(self) -> SourceStatus:
        if self.health in ("dead", "hung"):  # the process held the device: it is not followed
            return SourceStatus(state="error", last_error=self.error or GONE)
        return self.snapshot.source_status if self.snapshot else SourceStatus()

    @property
    def target(self):
        return self.snapshot.target if self.snapshot else None

    @property
    def operator_enabled(self) -> bool:
        return self.snapshot.operator_enabled if self.snapshot else False


def _receive(conn, inbox: queue.SimpleQueue) -> None:
    """The receiver thread: a process that stops mid-message blocks this thread, not the window."""
    while True:
        try:
            inbox.put(conn.recv())
        except (EOFError, OSError, ValueError):
            inbox.put(("gone",))
            return
        except Exception as exc:  # noqa: BLE001 - an unpicklable message must not end the link
            inbox.put(("failed", f"a message from the pipeline could not be read: {exc}"))
            return


def _deliver(conn, outbox: queue.SimpleQueue) -> None:
    """The sender thread: a process that stops reading blocks this thread, not the window."""
    while (message := outbox.get()) is not None:
        try:
            conn.send(message)
        except (OSError, EOFError, ValueError):
            return
