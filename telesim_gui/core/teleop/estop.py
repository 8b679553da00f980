"""The E-stop latch: one press stops every output at once and nothing leaves until reset.

Tripping happens on the caller's thread (the window's key press), not via the pipeline's queue:
every output's stop() is called right here, and the pipeline is flagged. Commands still in
flight are dropped at the output gate, so no command reaches a robot while latched.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable

from telesim_gui.core.events import Emitter


class EStopLatch:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latched = False
        self.reason = ""
        self.tripped_at: float | None = None
        self._stoppers: list[Callable[[], None]] = []
        self.changed: Emitter[bool] = Emitter()

    @property
    def latched(self) -> bool:
        return self._latched

    def on_trip(self, stop: Callable[[], None]) -> None:
        """Register something to stop at once when the latch trips (an output's stop())."""
        self._stoppers.append(stop)

    def trip(self, reason: str = "E-stop") -> None:
        with self._lock:
            first = not self._latched
            self._latched = True
            if first:
                self.reason, self.tripped_at = reason, time.monotonic()
        for stop in list(self._stoppers):  # every time: a second press stops again
            with contextlib.suppress(Exception):  # one failing output must not spare the others
                stop()
        if first:
            self.changed.emit(True)

    def reset(self) -> None:
        with self._lock:
            was = self._latched
            self._latched = False
            self.reason = ""
        if was:
            self.changed.emit(False)
