"""No valid sample for a while (100 ms by default): the arm decelerates to a hold and stays
there until the user engages again — a tracker that comes back must not yank the arm."""

from __future__ import annotations


class Watchdog:
    def __init__(self, timeout_s: float = 0.1):
        self.timeout_s = timeout_s
        self.last_valid: float | None = None
        self.trips = 0

    def feed(self, now: float) -> None:
        self.last_valid = now

    def expired(self, now: float) -> bool:
        return self.last_valid is None or now - self.last_valid > self.timeout_s

    def reset(self) -> None:
        self.last_valid = None
