"""The base every camera is built on, on the driver model of the pose sources and grippers.

A camera captures on a thread of its own (a DeviceThread) and keeps only its newest frame, so
whoever shows the picture asks `latest()` and never waits, and the capture never waits for them.
Whoever must have every picture (a recording's feed, core/recording/camera_feed.py) adds a
frame listener instead: `listener(seq, t, image)` is called on the capture thread with each
frame as it is captured, so a picture cannot be replaced before it is seen however late the
reader's own thread is run. A listener must only queue it (microseconds): the capture waits for
it. One that raises is counted (status().counts["listener errors"]), never stops the capture. `status()` says the state, frames captured, the rate measured, the frames
dropped (replaced before anyone took them) and why it fails.

connect() opens the device at once, so a camera that is not there fails with one message
(ConnectionError, state "error") and no retrying. A camera lost after that — unplugged, its
stream stopped, its file gone — shows "error" with the reason and is reopened every RETRY_S
until it is back, as the T42 gripper's port is; meanwhile there is no newest frame, so a
picture of a camera that is gone never passes for a live one.
"""

from __future__ import annotations

import abc
import contextlib
import threading
import time
from collections import Counter
from collections.abc import Callable

import numpy as np

from telesim_gui.core.devices.camera.frame import CameraFrame, CameraState, CameraStatus
from telesim_gui.core.devices.camera.newest_frame import NewestFrame
from telesim_gui.core.devices.camera.reader import CameraLost, FrameReader
from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.driver import Driver
from telesim_gui.core.devices.pose_source import RateMeter

RETRY_S = 0.5  # between attempts to reopen a lost camera
# How long close() waits for the capture thread. A stalled network read can outlast it (its own
# timeout is seconds); the thread then ends by itself, and its connection is already over.
JOIN_S = 1.0

FrameListener = Callable[[int, float, np.ndarray], None]  # (seq, monotonic capture time, RGB image)


class Camera(Driver, abc.ABC):
    """One camera. A subclass declares its spec (SCHEME, PARAMS) and implements `_open()`."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._lock = threading.Lock()  # guards everything below; held for microseconds
        self._slot = NewestFrame()
        self._rate = RateMeter()
        self._state: CameraState = "disconnected"
        self._last_error: str | None = None
        self._counts: Counter[str] = Counter()
        self._connection = 0  # which connect() the running thread belongs to; 0: none
        self._opened = 0  # the last connection number handed out
        self._worker: DeviceThread | None = None
        self._listeners: tuple[FrameListener, ...] = ()

    @property
    def simulated(self) -> bool:
        """A stand-in (a video file), not a device."""
        return self.SIMULATED

    @abc.abstractmethod
    def _open(self, count: Callable[[str], None]) -> FrameReader:
        """Open the device; ConnectionError with one message for people if it cannot be.
        `count(what)` counts an event of the reader's (status().counts)."""

    # --- what the app calls -------------------------------------------------------------

    def connect(self) -> None:
        with self._lock:
            if self._worker is not None and self._worker.running:
                return
            self._opened += 1
            connection = self._connection = self._opened
        try:
            reader = self._open(self._count)
        except ConnectionError as exc:
            self._fail(connection, str(exc))
            raise
        except Exception as exc:  # noqa: BLE001 - a library's surprise is still one message
            message = f"{self.name}: cannot be opened ({type(exc).__name__}: {exc})"
            self._fail(connection, message)
            raise ConnectionError(message) from None
        worker = DeviceThread()  # one per connection: a late thread of an old one stays stopped
        with self._lock:
            if connection != self._connection:  # closed while it was opening
                reader.release()
                return
            self._slot.reset()
            self._rate.reset()
            self._counts.clear()
            self._state, self._last_error = "connected", _notes(reader)
            self._worker = worker
            # Started under the lock: a close() now finds it started, so its stop holds.
            worker.start(lambda: self._capture(reader, worker, connection), f"camera {self.name}")

    def close(self) -> None:
        """Stop capturing and let the device go; from any thread, at any time, twice too."""
        with self._lock:
            self._connection = 0  # from now on the capture thread's frames are not taken
            self._slot.forget()
            self._rate.reset()
            worker, self._worker = self._worker, None
        if worker is not None:
            worker.stop(JOIN_S)
        with self._lock:
            if self._connection == 0:  # no connect() began meanwhile
                self._state = "disconnected"

    def latest(self) -> CameraFrame | None:
        """The newest frame, or None (not connected, lost, nothing captured yet). Never waits
        longer than a few assignments take; the same frame until a newer one is captured."""
        with self._lock:
            return self._slot.take()

    def add_frame_listener(self, listener: FrameListener) -> None:
        """Call `listener(seq, t, image)` on the capture thread for every frame from now on."""
        with self._lock:
            self._listeners = (*self._listeners, listener)

    def remove_frame_listener(self, listener: FrameListener) -> None:
        """No more calls to `listener` once this returns (one under way may still finish)."""
        with self._lock:
            self._listeners = tuple(f for f in self._listeners if f is not listener)

    def status(self) -> CameraStatus:
        with self._lock:
            newest = self._slot.newest
            return CameraStatus(self._state, self._slot.captured, self._rate.rate(), self._slot.dropped,
                                self._last_error, newest.width if newest else None,
                                newest.height if newest else None, self.simulated, dict(self._counts))

    def __enter__(self):
        self.connect()
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} {self._state}>"

    # --- the capture thread -------------------------------------------------------------

    def _capture(self, reader: FrameReader | None, worker: DeviceThread, connection: int) -> None:
        due: float | None = None  # when a paced reader (a file) gives its next picture
        try:
            while not worker.stopping.is_set() and connection == self._connection:
                if reader is None:
                    reader, due = self._reopen(worker, connection), None
                    continue
                if reader.period is not None:
                    due = _pace(due, reader.period, worker)
                    if worker.stopping.is_set():
                        break
                try:
                    image = reader.read()
                except CameraLost as lost:
                    reader = _release(reader)
                    self._lose(connection, str(lost))
                    continue
                except Exception as exc:  # noqa: BLE001 - a library's surprise is a lost camera
                    reader = _release(reader)
                    self._lose(connection, f"the capture failed ({type(exc).__name__}: {exc})")
                    continue
                self._publish(connection, image, time.monotonic())
        finally:
            _release(reader)

    def _publish(self, connection: int, image: np.ndarray, t: float) -> None:
        with self._lock:
            if connection != self._connection:
                return
            frame = self._slot.put(image, t)
            self._rate.record(t)
            listeners = self._listeners
        for listener in listeners:  # outside the lock: a listener may ask latest() or status()
            try:
                listener(frame.seq, t, frame.image)
            except Exception:  # noqa: BLE001 - a listener's fault must not end the capture
                self._count("listener errors")

    def _lose(self, connection: int, reason: str) -> None:
        with self._lock:
            if connection != self._connection:
                return
            self._slot.forget()
            self._state = "error"
            self._last_error = f"{self.name}: {reason} — reconnecting every {RETRY_S:g} s"

    def _reopen(self, worker: DeviceThread, connection: int) -> FrameReader | None:
        if worker.stopping.wait(RETRY_S):
            return None
        try:
            reader = self._open(self._count)
        except Exception:  # noqa: BLE001 - still gone: the "lost" message stays
            return None
        with self._lock:
            if connection != self._connection or worker.stopping.is_set():
                reader.release()
                return None
            self._counts["reconnects"] += 1
            self._state, self._last_error = "connected", _notes(reader)
        return reader

    def _fail(self, connection: int, message: str) -> None:
        with self._lock:
            if connection == self._connection:
                self._connection = 0
                self._state, self._last_error = "error", message

    def _count(self, what: str, n: int = 1) -> None:
        with self._lock:
            self._counts[what] += n


def _pace(due: float | None, period: float, worker: DeviceThread) -> float:
    """Wait until the next picture is due and return when that was. Behind by more than a
    picture (a stall), the schedule restarts from now: played late, never in a burst."""
    now = time.monotonic()
    if due is None or due + period < now:
        return now
    due += period
    if due > now:
        worker.stopping.wait(due - now)
    return due


def _release(reader: FrameReader | None) -> None:
    if reader is not None:
        with contextlib.suppress(Exception):
            reader.release()


def _notes(reader: FrameReader) -> str | None:
    return "; ".join(reader.notes) or None
