"""A phase's countdown on a monotonic clock, with pauses left out of the time it has run.

The clock is injected (`time.monotonic` in the app, a fake in tests), so nothing here sleeps or
reads the wall clock: an NTP step or a daylight-saving change cannot shorten a phase.
"""

from __future__ import annotations

from collections.abc import Callable


class PhaseClock:
    def __init__(self, clock: Callable[[], float], length_s: float, elapsed_s: float = 0.0):
        """A paused countdown of `length_s` that has already run `elapsed_s` (0 for a new phase,
        the last checkpoint for one picked up after a crash). resume() starts it."""
        self._clock = clock
        self.length_s = float(length_s)
        self._banked_s = float(elapsed_s)  # run time before the current stretch
        self._since: float | None = None  # clock reading when the current stretch began

    @property
    def paused(self) -> bool:
        return self._since is None

    @property
    def elapsed_s(self) -> float:
        """Time run so far, pauses excluded; may pass length_s until someone ends the phase."""
        if self._since is None:
            return self._banked_s
        return self._banked_s + max(self._clock() - self._since, 0.0)

    @property
    def remaining_s(self) -> float:
        return max(self.length_s - self.elapsed_s, 0.0)

    @property
    def expired(self) -> bool:
        return self.elapsed_s >= self.length_s

    def resume(self) -> None:
        if self._since is None:
            self._since = self._clock()

    def pause(self) -> None:
        if self._since is not None:
            self._banked_s = self.elapsed_s
            self._since = None
