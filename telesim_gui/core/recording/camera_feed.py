"""CameraFeed: cameras' pictures, as JPEG, into a recording's camera sink (camera_sink.py).

Every picture a camera captures is seen: the feed is the camera's frame listener (core/devices/
camera/camera.py), called on the camera's capture thread as each frame comes, and puts it — if
the rate cap (`fps`) lets it through — in a line of frames waiting to be encoded, bounded by
bytes (`max_waiting`, ~1 s of two 640x480 cameras). Polling the camera's newest frame instead
lost pictures under load: the capture replaced a frame before the polling thread was run. One
thread per camera, the sender, encodes what waits (OpenCV: RGB to BGR, then JPEG at `quality`;
OpenCV lets go of the interpreter while it works) and sends it to the recording's writer process
on a loopback socket of its own, never blocking: what the socket does not take yet waits in a
buffer of at most `max_pending` bytes, past which a new picture is dropped (and counted). The
capture never waits on the feed beyond a few assignments.

Counts per camera (`status()`): `taken` pictures the feed took, `sent` those the writer's socket
took whole, `skipped` the pictures over the rate cap (by design: not drops), `dropped` those it
could not encode or send in time — a full line or buffer, a failed encode, or one still unsent
when the recording went away.

The end, either way, loses no picture already taken: `stop()` (from any thread) and a recording
that ends (its writer closes its side of the connection, camera_sink.py) both stop the intake,
send what waits (up to FLUSH_S) and close the connection, which the writer reads to its end
before it ends the file. `ended` turns True; each status says how it ended ("stopped": told to;
"ended": the recording ended; "failed"). A writer that is gone (killed) loses what was on its
way, counted as dropped.
"""

from __future__ import annotations

import collections
import contextlib
import math
import select
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, Protocol

from telesim_gui.core.recording.camera_channel import channel_metadata, label_problem
from telesim_gui.core.recording.camera_sink import CameraSink, camera_message, frame_message, hello

SEND_S = 0.005  # how often the sender looks for pictures taken (and at its socket)
MAX_WAITING = 32 << 20  # bytes of pictures taken, not yet encoded: ~1 s of 640x480 at 30 fps
MAX_PENDING = 4 << 20  # bytes per camera the socket has not taken yet: ~2 s of 640x480 at 30 fps
BURST = 5.0  # pictures the rate cap lets through back to back: a camera catching up is not a skip
CONNECT_S = 5.0
FLUSH_S = 2.0
MAX_FPS = 1000.0

FeedState = Literal["connecting", "feeding", "stopped", "ended", "failed"]


class FeedCamera(Protocol):
    """What the feed needs of a camera (core/devices/camera's Camera is one): a listener called
    on its capture thread with (seq, monotonic capture time, RGB HxWx3 uint8 image)."""

    name: str

    def add_frame_listener(self, listener: Callable[[int, float, Any], None]) -> None: ...

    def remove_frame_listener(self, listener: Callable[[int, float, Any], None]) -> None: ...


@dataclass(frozen=True)
class CameraFeedStatus:
    label: str
    spec: str  # the camera's name: its spec, a stream's password as ***
    state: FeedState
    taken: int = 0
    sent: int = 0
    skipped: int = 0  # over the rate cap: by design, not a drop
    dropped: int = 0
    bytes_sent: int = 0
    message: str | None = None  # why it ended or failed

    @property
    def line(self) -> str:
        why = f" ({self.message})" if self.message and self.state in ("ended", "failed") else ""
        return (f"{self.label} {self.spec}: {self.sent} pictures sent, {self.dropped} dropped, "
                f"{self.skipped} skipped over the rate cap; {self.state}{why}")


def feed_problem(cameras: Mapping[str, Any], fps: float, quality: int) -> str | None:
    """Why a feed of `cameras` at `fps` and `quality` cannot be, or None."""
    if not cameras:
        return "no camera to feed"
    for label in cameras:
        problem = label_problem(label)
        if problem:
            return problem
    if not (isinstance(fps, int | float) and math.isfinite(fps) and 0 < fps <= MAX_FPS):
        return f"a camera rate of {fps:g} fps is not one (above 0, at most {MAX_FPS:g} a second)"
    if not (isinstance(quality, int) and 1 <= quality <= 100):
        return f"a JPEG quality of {quality} is not one (a whole number 1..100)"
    return None


class CameraFeed:
    """`cameras` by label (the channel /camera/<label>/compressed); ValueError for a bad label,
    rate or quality. The threads start at once; the window never waits on them."""

    def __init__(self, cameras: Mapping[str, FeedCamera], sink: CameraSink, fps: float = 30.0,
                 quality: int = 80, *, max_pending: int = MAX_PENDING, max_waiting: int = MAX_WAITING) -> None:
        problem = feed_problem(cameras, fps, quality)
        if problem:
            raise ValueError(problem)
        self.sink = sink
        self._lanes = [_Lane(label, camera, sink, float(fps), int(quality), max_pending, max_waiting)
                       for label, camera in cameras.items()]
        for lane in self._lanes:
            lane.thread.start()

    @property
    def labels(self) -> list[str]:
        return [lane.label for lane in self._lanes]

    def status(self) -> dict[str, CameraFeedStatus]:
        return {lane.label: lane.status() for lane in self._lanes}

    @property
    def ended(self) -> bool:
        """Every camera's thread is done (stopped, or its sink went away)."""
        return not any(lane.thread.is_alive() for lane in self._lanes)

    def stop(self, timeout: float = FLUSH_S + 1.0) -> None:
        """Take no more pictures, send those taken, then close; from any thread, twice too."""
        for lane in self._lanes:
            lane.stopping.set()
        deadline = time.monotonic() + timeout
        for lane in self._lanes:
            if lane.thread is not threading.current_thread():
                lane.thread.join(max(deadline - time.monotonic(), 0.0))

    def __enter__(self) -> CameraFeed:
        return self

    def __exit__(self, *exc_info) -> None:
        self.stop()


class _Lane:
    """One camera's intake (its capture thread), its sender thread and counts. Each count is
    written by one thread only; the line of frames waiting is shared under `_line_lock`."""

    def __init__(self, label: str, camera: FeedCamera, sink: CameraSink, fps: float, quality: int,
                 max_pending: int, max_waiting: int) -> None:
        self.label, self.camera, self.sink = label, camera, sink
        self.fps, self.quality, self.max_pending, self.max_waiting = fps, quality, max_pending, max_waiting
        self.spec = str(getattr(camera, "name", label))
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._send_all, name=f"camera feed {label}", daemon=True)
        self.state: FeedState = "connecting"
        self.message: str | None = None
        self._line_lock = threading.Lock()  # held for a few assignments, on either thread
        self._waiting: collections.deque = collections.deque()  # (seq, t, image) taken, not yet encoded
        self._waiting_bytes = 0
        self._listening = False
        # The intake's counts (the camera's capture thread):
        self.taken = self.skipped = self._overflow = 0
        self._last_t: float | None = None
        self._allowance = BURST
        # The sender's:
        self.sent = self.bytes_sent = self._lost = 0
        self._pending = bytearray()
        self._frame_ends: collections.deque[int] = collections.deque()  # in bytes queued since connect
        self._queued = self._written = 0
        self._announced = False

    @property
    def dropped(self) -> int:
        return self._overflow + self._lost

    def status(self) -> CameraFeedStatus:
        return CameraFeedStatus(self.label, self.spec, self.state, self.taken, self.sent, self.skipped,
                                self.dropped, self.bytes_sent, self.message)

    # --- the intake, on the camera's capture thread ------------------------------------------------
    def _listen(self) -> None:
        self.camera.add_frame_listener(self._on_frame)
        self._listening = True

    def _stop_listening(self) -> None:
        if self._listening:
            self._listening = False
            with contextlib.suppress(Exception):  # a camera already closed: nothing comes anyway
                self.camera.remove_frame_listener(self._on_frame)

    def _on_frame(self, seq: int, t: float, image) -> None:
        """A picture as the camera captured it: into the line (within the rate cap and the
        line's bytes), never waiting — the capture thread is the camera's."""
        if self.stopping.is_set() or not self._admit(float(t)):
            return
        size = int(getattr(image, "nbytes", 0))
        with self._line_lock:
            if self._waiting and self._waiting_bytes + size > self.max_waiting:
                self._overflow += 1  # the sender is far behind: this picture gives way
                return
            self._waiting.append((int(seq), float(t), image))
            self._waiting_bytes += size
        self.taken += 1

    def _admit(self, t: float) -> bool:
        """Whether to take a picture captured at `t`: within the rate cap (BURST back to back,
        then `fps` a second). Those over it are skipped, by design — not drops."""
        elapsed = math.inf if self._last_t is None else max(t - self._last_t, 0.0)
        self._last_t = t
        self._allowance = min(BURST, self._allowance + elapsed * self.fps)
        if self._allowance < 1.0:
            self.skipped += 1
            return False
        self._allowance -= 1.0
        return True

    def _next_waiting(self):
        with self._line_lock:
            if not self._waiting:
                return None
            item = self._waiting.popleft()
            self._waiting_bytes -= int(getattr(item[2], "nbytes", 0))
            return item

    def _forget_waiting(self) -> int:
        with self._line_lock:
            n = len(self._waiting)
            self._waiting.clear()
            self._waiting_bytes = 0
            return n

    # --- the sender -----------------------------------------------------------------------------
    def _send_all(self) -> None:
        cv2 = _load_cv2()
        if cv2 is None:
            self._end("failed", "needs the Python package cv2 (pip install opencv-python-headless)")
            return
        try:
            sock = socket.create_connection((self.sink.host, self.sink.port), timeout=CONNECT_S)
        except OSError as exc:
            self._end("failed", f"the recording at {self.sink.host}:{self.sink.port} cannot be reached "
                                f"({exc.strerror or exc})")
            return
        try:
            sock.setblocking(False)
            self._queue(hello(self.sink), frame=False)
            self.state = "feeding"
            self._listen()
            ending = self._feed(sock, cv2)
            if ending is not None:
                self._flush(sock, cv2, ending)
        finally:
            self.stopping.set()
            self._stop_listening()  # however this ended
            with contextlib.suppress(OSError):
                sock.close()

    def _feed(self, sock: socket.socket, cv2) -> FeedState | None:
        """Encode and send until told to stop ("stopped"), or the recording is ending ("ended":
        the writer closed its side, so what is taken still goes in); None if the sink is gone."""
        while not self.stopping.is_set():
            while (item := self._next_waiting()) is not None:
                self._encode_and_queue(item, cv2)
            if not self._send(sock):
                return None
            readable, _, _ = select.select([sock], [sock] if self._pending else [], [], SEND_S)
            if readable and not _still_open(sock):
                return "ended"
        return "stopped"

    def _encode_and_queue(self, item, cv2) -> None:
        seq, t, image = item
        try:
            bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
            ok, encoded = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self.quality])
        except Exception as exc:  # noqa: BLE001 - a picture OpenCV cannot take is one drop, said
            ok, self.message = False, f"a picture could not be encoded ({type(exc).__name__}: {exc})"
        if not ok:
            self._lost += 1
            return
        height, width = int(image.shape[0]), int(image.shape[1])
        if not self._announced:
            metadata = channel_metadata(self.spec, width, height, self.fps, self.quality)
            self._queue(camera_message(self.label, metadata), frame=False)
            self._announced = True
        message = frame_message(self.label, t, seq, width, height, encoded.tobytes())
        if len(self._pending) + len(message) > self.max_pending:
            self._lost += 1  # the writer is behind: this picture, not the camera, gives way
            return
        self._queue(message, frame=True)

    def _queue(self, message: bytes, frame: bool) -> None:
        self._pending += message
        self._queued += len(message)
        if frame:
            self._frame_ends.append(self._queued)

    def _send(self, sock: socket.socket) -> bool:
        """Hand the socket what it takes now; False (the feed has ended) if the sink is gone."""
        if not self._pending:
            return True
        try:
            n = sock.send(self._pending)
        except (BlockingIOError, InterruptedError):
            return True
        except OSError as exc:
            self._end("ended", f"the recording ended ({exc.strerror or exc})")
            return False
        del self._pending[:n]
        self._written += n
        self.bytes_sent += n
        while self._frame_ends and self._frame_ends[0] <= self._written:
            self._frame_ends.popleft()
            self.sent += 1
        return True

    def _flush(self, sock: socket.socket, cv2, state: FeedState) -> None:
        """Stopping, or the recording ending: no more pictures taken; those taken are encoded
        and sent (up to FLUSH_S; the writer reads them before it ends the file), then our side
        of the connection is closed, which tells the writer this camera is done."""
        self.stopping.set()
        self._stop_listening()
        deadline = time.monotonic() + FLUSH_S
        while time.monotonic() < deadline and (item := self._next_waiting()) is not None:
            self._encode_and_queue(item, cv2)
        while self._pending and time.monotonic() < deadline:
            if not self._send(sock):
                return
            if self._pending:
                select.select([], [sock], [], min(max(deadline - time.monotonic(), 0.0), 0.05))
        with contextlib.suppress(OSError):
            sock.shutdown(socket.SHUT_WR)  # the writer reads its end of file: nothing more comes
        unsent = len(self._frame_ends) + self._forget_waiting()
        self._lost += unsent
        self._frame_ends.clear()
        why = "the recording ended" if state == "ended" else None
        self.state = state
        self.message = f"{unsent} pictures were still unsent" + (f" ({why})" if why else "") if unsent else why

    def _end(self, state: FeedState, why: str) -> None:
        self.stopping.set()
        self._stop_listening()
        self._lost += len(self._frame_ends) + self._forget_waiting()  # taken, never reached the recording
        self._frame_ends.clear()
        self._pending.clear()
        self.state, self.message = state, why


def _still_open(sock: socket.socket) -> bool:
    """The writer sends nothing: a readable socket means it closed (or broke) the connection."""
    try:
        return sock.recv(1 << 12) != b""
    except (BlockingIOError, InterruptedError):
        return True
    except OSError:
        return False


def _load_cv2():
    try:
        import cv2
    except ImportError:
        return None
    return cv2
