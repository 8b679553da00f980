"""The base every pose source (UDP, OpenVR, ROS, SpaceMouse, …) is built on.

A source runs on its own (usually a background thread) and the 500 Hz pipeline only ever asks it
for the newest sample. So the contract is: `latest()` never blocks and never raises, and
everything a user needs to diagnose a silent tracker (state, rate, drops by reason, last error) is
in one `status()` snapshot the GUI can poll.
"""

from __future__ import annotations

import abc
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Generic, Literal, TypeVar

from telesim_gui.core.devices.driver import Driver
from telesim_gui.core.messages.sample import PoseSample

T = TypeVar("T")

SourceState = Literal["disconnected", "connected", "error"]


@dataclass(frozen=True)
class SourceStatus:
    """A snapshot of a source's health, cheap enough to poll from the GUI a few times a second."""

    state: SourceState = "disconnected"
    rate_hz: float = 0.0  # samples accepted during the last second
    received: int = 0  # samples accepted since connect()
    dropped: dict[str, int] = field(default_factory=dict)  # reason -> count; only reasons seen
    last_error: str | None = None

    @property
    def dropped_total(self) -> int:
        return sum(self.dropped.values())


class LatestValue(Generic[T]):
    """A one-slot mailbox: the writer overwrites, the reader gets the newest value or None.

    Deliberately lock-free: rebinding one attribute is atomic in CPython (and per-object locked in
    free-threaded builds), so the reader can never see a torn value and can never be made to wait
    by a writer that is busy — which is what the real-time pipeline needs.
    """

    def __init__(self) -> None:
        self._value: T | None = None

    def set(self, value: T | None) -> None:
        self._value = value

    def get(self) -> T | None:
        return self._value


class RateMeter:
    """Events per second over a sliding window (default the last second), thread-safe.

    Keeps one timestamp per event in the window: exact, and bounded by rate × window, which for
    trackers (≤ a few kHz) is tiny. The clock is injectable so tests need not sleep.
    """

    def __init__(self, window: float = 1.0, clock: Callable[[], float] = time.monotonic) -> None:
        if window <= 0:
            raise ValueError(f"RateMeter window must be positive, got {window}")
        self._window = window
        self._clock = clock
        self._times: deque[float] = deque()
        self._lock = threading.Lock()

    def record(self, now: float | None = None) -> None:
        now = self._clock() if now is None else now
        with self._lock:
            self._times.append(now)
            self._prune(now)

    def rate(self, now: float | None = None) -> float:
        now = self._clock() if now is None else now
        with self._lock:
            self._prune(now)
            return len(self._times) / self._window

    def reset(self) -> None:
        with self._lock:
            self._times.clear()

    def _prune(self, now: float) -> None:
        cutoff = now - self._window
        while self._times and self._times[0] <= cutoff:
            self._times.popleft()


class PoseSource(Driver, abc.ABC):
    """One tracked device. Subclasses implement connect()/close() and feed samples with
    `_publish()`, rejected input with `_drop(reason)` and failures with `_set_state("error", …)`;
    all three may be called from any thread.
    """

    # How long the pipeline's watchdog lets this source stay silent before it holds the arm (s);
    # None: the pipeline's own setting (100 ms). Network sources that stall (rosbridge) set more.
    watchdog_s: float | None = None

    def __init__(self, name: str) -> None:
        self.name = name
        self._latest: LatestValue[PoseSample] = LatestValue()
        self._rate = RateMeter()
        self._lock = threading.Lock()  # guards the counters and state below, never latest()
        self._received = 0
        self._dropped: Counter[str] = Counter()
        self._state: SourceState = "disconnected"
        self._last_error: str | None = None
        self._arrived = threading.Event()  # set by every publish; only the pipeline waits on it

    # --- the interface the pipeline and the GUI use ---

    @abc.abstractmethod
    def connect(self) -> None:
        """Start receiving. Raises (and leaves status "error") if the device cannot be opened."""

    @abc.abstractmethod
    def close(self) -> None:
        """Stop receiving and release the device promptly; safe to call twice."""

    def latest(self) -> PoseSample | None:
        """The newest sample, or None if none arrived since connect(). Never blocks.

        The same sample is returned until a newer one arrives: callers judge staleness from
        `sample.received`.
        """
        return self._latest.get()

    def wait_for_sample(self, after: PoseSample | None, timeout: float) -> bool:
        """Block until the newest sample is not `after`, or for `timeout` s: True if one came.

        Lets the pipeline answer a sample the moment it arrives instead of at its next tick.
        Meant for one waiter (the pipeline's thread).
        """
        deadline = time.monotonic() + timeout
        while True:
            self._arrived.clear()  # cleared before looking: a publish after the look sets it again
            if self._latest.get() is not after:
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self._arrived.wait(remaining):
                return self._latest.get() is not after

    def status(self) -> SourceStatus:
        with self._lock:
            return SourceStatus(
                state=self._state,
                rate_hz=self._rate.rate(),
                received=self._received,
                dropped=dict(self._dropped),
                last_error=self._last_error,
            )

    def __enter__(self):
        self.connect()
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} {self._state}>"

    # --- for subclasses ---

    def _reset(self) -> None:
        """Forget samples and counts, e.g. on (re)connect, so status describes this session."""
        self._latest.set(None)
        self._rate.reset()
        with self._lock:
            self._received = 0
            self._dropped.clear()
            self._last_error = None

    def _publish(self, sample: PoseSample) -> None:
        with self._lock:
            self._received += 1
        self._rate.record()
        self._latest.set(sample)
        self._arrived.set()

    def _drop(self, reason: str) -> None:
        with self._lock:
            self._dropped[reason] += 1

    def _note_error(self, message: str) -> None:
        """Record a problem that does not stop the source (shown in status().last_error)."""
        with self._lock:
            self._last_error = message

    def _set_state(self, state: SourceState, error: str | None = None) -> None:
        with self._lock:
            self._state = state
            if error is not None:
                self._last_error = error
        if state != "connected":
            # A source that is not receiving has no "newest" sample: never let the pipeline keep
            # steering from the last pose of a dead connection.
            self._latest.set(None)
