"""`circle`: a simulated hand that draws a horizontal circle through the robot's home TCP.

A plug-in's whole contract with telesim-gui is here: a PoseSource that declares its scheme,
title and parameters, builds itself from the session's pieces (DriverContext), publishes samples
from a thread of its own and says in status() what it is doing. The hand starts at the TCP's home
pose, so engaging it makes no jump.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from telesim_gui.core.devices.driver import DriverContext, Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.messages.sample import PoseSample

MAX_RADIUS_M = 0.3  # beyond this the circle leaves a small arm's reach from home


class CircleSource(PoseSource):
    SCHEME, TITLE, SIMULATED = "circle", "Circle (sample plug-in)", True
    PARAMS = (
        Param("radius", float, 0.05, help=f"circle radius, m (above 0, at most {MAX_RADIUS_M})"),
        Param("period", float, 4.0, help="seconds per turn (above 0)"),
        Param("rate_hz", float, 90.0, key="rate", help="samples a second (1 to 1000)"),
    )

    @classmethod
    def create(cls, values, context: DriverContext):
        if context.home_tcp is None:
            raise ValueError("circle: needs the robot's home pose (connect it in a session)")
        return cls(*context.home_tcp, **values)

    def __init__(self, home_position, home_orientation, radius: float = 0.05, period: float = 4.0,
                 rate_hz: float = 90.0) -> None:
        if not 0 < radius <= MAX_RADIUS_M:
            raise ValueError(f"radius: {radius} m is outside 0…{MAX_RADIUS_M}")
        if not period > 0:
            raise ValueError(f"period: {period} s must be above 0")
        if not 1 <= rate_hz <= 1000:
            raise ValueError(f"rate: {rate_hz} Hz is outside 1…1000")
        super().__init__(f"circle r={radius} m")
        self.home = np.array(home_position, dtype=float)
        self.orientation = np.array(home_orientation, dtype=float)
        self.radius, self.period, self.rate_hz = radius, period, rate_hz
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def position_at(self, t: float) -> np.ndarray:
        """Where the hand is `t` s into a turn: on a circle whose edge is the home position."""
        angle = 2 * math.pi * t / self.period
        return self.home + self.radius * np.array([math.cos(angle) - 1.0, math.sin(angle), 0.0])

    def connect(self) -> None:
        if self._thread is not None:
            return
        self._reset()
        self._stop.clear()
        self._set_state("connected")
        self._thread = threading.Thread(target=self._run, name="circle source", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        self._set_state("disconnected")  # and with it no newest sample

    def _run(self) -> None:
        start = time.monotonic()
        while not self._stop.wait(1.0 / self.rate_hz):
            now = time.monotonic()
            self._publish(PoseSample(t=now - start, position=self.position_at(now - start),
                                     orientation=self.orientation, engage=True, frame="robot",
                                     received=now))
