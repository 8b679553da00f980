"""Runs the pipeline at its fixed rate in a worker thread and hands every command on.

Slot k's command is for time start + k·period and is computed at the latest by then; it is
computed earlier — as soon as a new sample arrives, but never before slot k−1's time — so a
sample is answered when it comes rather than at the next tick (up to a period sooner), while
the commands stay one per period as the caps assume. Deadlines are absolute, so one late cycle
does not shift the rest; a slot missed altogether is skipped, not made up, and counted.
Consumers get each command through a callback that must be quick (the renderer's latest-value
setter, a queue put): no disk I/O here.
"""

from __future__ import annotations

import gc
import queue
import sys
import threading
import time
from collections.abc import Callable

import numpy as np

from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.motion.pipeline import MotionPipeline
from telesim_gui.core.motion.realtime import promote_current_thread
from telesim_gui.core.motion.ring import FloatRing

SWITCH_INTERVAL_S = 0.0005  # the GIL changes hands often enough for a 2 ms loop beside a GUI


class PipelineRunner:
    def __init__(self, pipeline: MotionPipeline, source: PoseSource,
                 sinks: list[Callable[[JointCommand], None]] | None = None, clock=time.monotonic,
                 history: int = 60_000, realtime_priority: int | None = None):
        """`history`: how many cycle and latency figures are kept (the newest; a GUI session runs
        for hours, the benchmark for seconds). `realtime_priority`: the loop thread's SCHED_FIFO
        priority (None: TELESIM_RT_PRIORITY or the default; 0: ordinary scheduling)."""
        self.pipeline = pipeline
        self.source = source
        self.sinks = list(sinks or [])
        self.clock = clock
        self.period = pipeline.dt
        self.cycles = 0
        self.overruns = 0
        # Read by other threads while the loop appends: rings, never deques (core/motion/ring.py).
        self.cycle_s = FloatRing(history)  # time inside step(), per cycle
        self.latency_s = FloatRing(history)  # sample measured (or arrived) → its command
        # Commands from other threads (the window) are applied here, between two cycles, so no
        # stage is ever changed under a running step.
        self.inbox: queue.SimpleQueue = queue.SimpleQueue()
        self.handle_command: Callable[[object], None] | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: str | None = None
        self.started_at: float | None = None
        self.stopped_at: float | None = None
        self.realtime_priority = realtime_priority
        # Set after every cycle: work that must share the interpreter with the loop (the window's
        # snapshots) waits for it and runs in the gap before the next slot, not across a cycle.
        self.cycle_done = threading.Event()
        self.realtime = False
        self.scheduling = "not started"  # how the loop's thread is scheduled, for people

    def now(self) -> float:
        """Pipeline time (s since the loop started), the clock commands are stamped with."""
        return 0.0 if self.started_at is None else self.clock() - self.started_at

    def start(self) -> None:
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        self._thread = threading.Thread(target=self._run, name="motion-pipeline", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def post(self, command: object) -> None:
        """Queue a command for the pipeline's thread (applied before the next cycle)."""
        self.inbox.put(command)

    def _drain(self) -> None:
        while not self.inbox.empty():
            command = self.inbox.get_nowait()
            if self.handle_command is not None:
                self.handle_command(command)

    def run_for(self, seconds: float) -> None:
        self.start()
        self._stop.wait(seconds)
        self.stop()

    @property
    def rate_hz(self) -> float:
        if self.started_at is None or self.stopped_at is None or self.stopped_at <= self.started_at:
            return 0.0
        return self.cycles / (self.stopped_at - self.started_at)

    def _run(self) -> None:
        # self.source is read every cycle: the window may swap it (connect another device).
        self.realtime, self.scheduling = promote_current_thread(self.realtime_priority)
        # Whatever exists now (the twin, the profile, a window's widgets) lives as long as the
        # loop: frozen, a full collection no longer walks it inside a 2 ms cycle (6.6 ms for the
        # 41 000 objects of a Baxter controller, measured; under 0.01 ms once they are frozen).
        gc.freeze()
        step, sinks, clock, period = self.pipeline.step, self.sinks, self.clock, self.period
        watchdog = getattr(self.pipeline, "watchdog", None)  # the naive baseline has none
        start = self.started_at = clock()
        last_sample = None
        k = 0  # the slot computed next
        try:
            while not self._stop.is_set():
                due = start + k * period
                now = clock()
                if now > due + period:  # a whole slot went by unanswered: skip to the next one
                    self.overruns += 1
                    k = int(np.ceil((now - start) / period))
                    due = start + k * period
                if now < due - period:
                    time.sleep(due - period - now)  # never more than one slot ahead
                if clock() < due:
                    self.source.wait_for_sample(last_sample, due - clock())
                if not self.inbox.empty():
                    self._drain()
                began = clock()
                source = self.source
                if watchdog is not None:  # each cycle: the window may have swapped the source
                    watchdog.use(getattr(source, "watchdog_s", None))
                sample = source.latest()
                cmd = step(sample, k * period)
                done = clock()
                self.cycle_s.append(done - began)
                if sample is not None and sample is not last_sample:
                    last_sample = sample
                    self.latency_s.append(time.monotonic() - sample_origin(sample))
                for sink in sinks:
                    sink(cmd)
                self.cycles += 1
                self.cycle_done.set()
                k += 1
        except Exception as exc:  # the loop must say why it stopped, not die silently
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self.stopped_at = clock()


def sample_origin(sample) -> float:
    """When the pose was measured, on this machine's clock: the sender's estimate where its source
    can tell (time on the wire and in the sender counts as latency too), else its arrival."""
    measured = getattr(sample, "measured", None)
    return sample.received if measured is None else measured
