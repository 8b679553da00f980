"""No valid sample for a while (100 ms by default, or the source's own watchdog_s): the arm
decelerates to a hold and stays there until the user engages again — a tracker that comes back
must not yank the arm."""

from __future__ import annotations


class Watchdog:
    def __init__(self, timeout_s: float = 0.1):
        self.timeout_s = self.default_s = timeout_s
        self.last_valid: float | None = None
        self.trips = 0

    def use(self, source_timeout_s: float | None) -> None:
        """The source's own allowance (PoseSource.watchdog_s), or the default when it has none."""
        self.timeout_s = self.default_s if source_timeout_s is None else source_timeout_s

    def feed(self, now: float) -> None:
        self.last_valid = now

    def expired(self, now: float) -> bool:
        return self.last_valid is None or now - self.last_valid > self.timeout_s

    def reset(self) -> None:
        self.last_valid = None
