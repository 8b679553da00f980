"""A hand-turned monotonic clock for code that takes a `clock` callable (study sessions, the
replay's playback, rate meters): the test moves time, so nothing waits and nothing flakes.

It starts well away from 0 because a real time.monotonic() does, and code that treats 0 as
"never" must not pass by luck. It only goes forward, as a monotonic clock does.
"""

from __future__ import annotations


class FakeClock:
    def __init__(self, start: float = 1000.0) -> None:
        self.now = float(start)

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError(f"a monotonic clock does not go back ({seconds} s)")
        self.now += seconds
