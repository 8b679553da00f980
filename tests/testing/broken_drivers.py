"""Drivers made to break one rule each, beside a healthy one they derive from, so a test can
show the conformance suite catches exactly that rule (test_the_suite_catches_breakage.py)."""

from __future__ import annotations

import threading

import numpy as np

from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.robot_output import SimRobotOutput
from telesim_gui.core.messages.sample import PoseSample


class SteadySource(PoseSource):
    """A healthy source: a hand held still, published at 100 Hz from a thread of its own."""

    SCHEME, TITLE, SIMULATED = "steady", "A steady hand", True
    PARAMS = (Param("ratio", float, 1.0, help="a number the source divides by"),)
    ORIENTATION = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def create(cls, values, context):
        if values["ratio"] == 0:
            raise ValueError("ratio: must not be 0")
        return cls()

    def __init__(self) -> None:
        super().__init__(self.SCHEME)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def connect(self) -> None:
        if self._thread is not None:
            return
        self._reset()
        self._stop.clear()
        self._set_state("connected")
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        self._set_state("disconnected")

    def _run(self) -> None:
        import time

        while not self._stop.wait(0.01):
            now = time.monotonic()
            self._publish(PoseSample(t=now, position=np.array([0.3, 0.0, 0.3]),
                                     orientation=np.array(self.ORIENTATION), received=now))


class BadQuaternionSource(SteadySource):
    """Its orientation is not a unit quaternion."""

    SCHEME = "bad-quaternion"
    ORIENTATION = (0.0, 0.0, 0.0, 2.0)


class StickySource(SteadySource):
    """Closed, it still hands out its last sample: the pipeline would steer from a dead link."""

    SCHEME = "sticky"

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        with self._lock:
            self._state = "disconnected"  # …without _set_state(), which forgets the sample


class CrashingSource(SteadySource):
    """A bad parameter is a crash (ZeroDivisionError), not a message."""

    SCHEME = "crashing"

    @classmethod
    def create(cls, values, context):
        cls.scale = 1.0 / values["ratio"]
        return cls()


class UndocumentedSource(SteadySource):
    """An option without its help: the panel's form and --help would show a bare name."""

    SCHEME = "undocumented"
    PARAMS = (Param("ratio", float, 1.0),)


class HangingStopOutput(SimRobotOutput):
    """stop() never returns: the E-stop, which calls it directly, would hang behind it."""

    SCHEME = "hanging-stop"

    def _halt(self) -> None:
        threading.Event().wait()


class LeakyOutput(SimRobotOutput):
    """send() delivers whatever the state: a stopped robot would still be driven."""

    SCHEME = "leaky"

    def send(self, command) -> None:
        self._deliver(command)
        with self._lock:
            self._sent += 1
