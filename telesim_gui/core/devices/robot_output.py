"""Where released joint commands go: the base every robot output (ROS, UR RTDE, …) builds on,
and the simulated robot used when no robot is connected.

Contract: `send()` never blocks the pipeline (a real driver hands the command to its own thread);
`stop()` (OutputLink) works from any thread and takes effect at once — the E-stop calls it.
"""

from __future__ import annotations

import abc
import time
from dataclasses import dataclass, field

import numpy as np

from telesim_gui.core.devices.output_link import OutputLink
from telesim_gui.core.devices.pose_source import RateMeter
from telesim_gui.core.messages.command import JointCommand


@dataclass(frozen=True)
class OutputStatus:
    state: str = "disconnected"  # disconnected | connected | stopped | error
    rate_hz: float = 0.0
    sent: int = 0
    last_error: str | None = None
    counts: dict[str, int] = field(default_factory=dict)  # e.g. {"reconnects": 1}


class RobotOutput(OutputLink, abc.ABC):
    @property
    def simulated(self) -> bool:
        """A stand-in: the window draws no ghost for it and the twin's detections count."""
        return self.SIMULATED

    def __init__(self, name: str):
        super().__init__(name)
        self._rate = RateMeter()
        self._sent = 0

    @abc.abstractmethod
    def connect(self) -> None: ...

    @abc.abstractmethod
    def close(self) -> None: ...

    @abc.abstractmethod
    def _deliver(self, command: JointCommand) -> None:
        """Hand one command to the robot (quickly)."""

    @abc.abstractmethod
    def _halt(self) -> None:
        """Make the robot stop now (a protective stop), from any thread."""

    def send(self, command: JointCommand) -> None:
        if not self.delivering:
            return
        self._deliver(command)
        self._rate.record()
        with self._lock:
            self._sent += 1

    def reported_joints(self) -> np.ndarray | None:
        """Joint positions the robot says it is at, or None if it does not report them."""
        return None

    def reported_state(self) -> tuple[np.ndarray, float] | None:
        """(joints, when they were measured on time.monotonic()), or None.

        The time is the measurement's, not the reading's: joint states that stopped coming must
        age from when they came, or a value held for a while is trusted for that long again.
        Drivers that keep an arrival time override this; the default says "now"."""
        q = self.reported_joints()
        return None if q is None else (q, time.monotonic())

    def withhold(self) -> None:
        """This cycle's command is not for the robot (a hold, the E-stop). A driver that streams
        a remembered target on its own (servoJ) forgets it, so the robot is not driven on to
        where the arm was headed; others need nothing."""

    # Whether commands that do not track (disengaged, holding) still reach the robot. An output
    # that streams only while engaged (servoJ) leaves the robot where its own controller stopped
    # it, and the twin must then take the robot's position rather than brake on its own.
    STREAMS_HOLDS = True

    def status(self) -> OutputStatus:
        with self._lock:
            return OutputStatus(self._state, self._rate.rate(), self._sent, self._last_error, dict(self._counts))


class JointsWithArrival:
    """For drivers that keep each joint state with its arrival time and override
    reported_state(): the joints alone follow from it, aged the same way."""

    def reported_joints(self) -> np.ndarray | None:
        state = self.reported_state()
        return None if state is None else state[0]


class SimRobotOutput(RobotOutput):
    """A stand-in for a robot controller (none can run here): it follows each command with a
    first-order lag, as a servo loop would, and reports where it is."""

    SCHEME, TITLE, SIMULATED = "twin", "Twin only (simulated robot)", True

    @classmethod
    def create(cls, values, context):
        return cls(context.profile.dof, context.profile.arm.home)

    def __init__(self, n_joints: int, start, time_constant_s: float = 0.03):
        super().__init__("simulated robot")
        self._q = np.array(start, dtype=float)
        self._t: float | None = None
        self._tau = time_constant_s
        assert len(self._q) == n_joints

    def connect(self) -> None:
        self._set_state("connected")

    def close(self) -> None:
        self._set_state("disconnected")

    def _deliver(self, command: JointCommand) -> None:
        dt = 0.0 if self._t is None else max(command.t - self._t, 0.0)
        self._t = command.t
        alpha = 1.0 - np.exp(-dt / self._tau) if dt > 0 else 1.0
        self._q = self._q + alpha * (np.asarray(command.q) - self._q)

    def _halt(self) -> None:
        self._t = None  # it holds where it is

    def reported_joints(self) -> np.ndarray | None:
        return None if self._state == "disconnected" else self._q.copy()
