"""The recording's writer, in a process of its own: the child side of RecorderProcess.

It waits for one `Open` on its command pipe (so it can be started ahead of time, as a standby,
and a study phase's recording opens in milliseconds), opens a SessionRecorder, and then turns
the frames on its data pipe into `record()` calls. All the Python work of a recording — JSON,
compression, the MCAP chunks, fsync — happens here, under this process's own interpreter lock,
so none of it can stall the 500 Hz loop (see recorder_process.py for why that matters).

Data frames: a 4-byte little-endian length, then a pickled list of (topic, t, value). An empty
frame (length 0) ends the recording. End of file — the pipeline's process died, even by
SIGKILL — ends it too: what arrived is written and the file gets its summary.

Camera pictures come another way, never through the pipeline's process: the writer listens on
a loopback socket of its own (camera_sink.py), whose address and token go back in `Opened`, and
any number of camera feeds connect to it. The pump waits on the data pipe, the command pipe and
those sockets at once. A picture carries its capture time (monotonic); the session's clock —
the monotonic time of session t = 0 — comes with `Open` or later in a `SetClock` (`run` knows
it only once its loop has started); pictures that come before it are held (up to HOLD_BYTES),
and a picture taken before the session began is no part of it and is not recorded. At the end
the feeds still connected are told and read to their end (up to FEEDS_END_S): what they had
taken is in the file (camera_sink.py).

The process runs above ordinary priority (process_priority.py): at ordinary priority, beside a
loaded machine's busy processes, it fell a minute behind a 500 Hz session with two cameras.
"""

from __future__ import annotations

import collections
import contextlib
import os
import pickle
import select
import signal
import struct
import time
from dataclasses import dataclass

HEADER = struct.Struct("<I")
STATUS_S = 0.25  # how often the counts go back to the parent while recording
READ_BYTES = 1 << 20
HOLD_BYTES = 32 << 20  # camera pictures that came before the session's clock, at most
FEEDS_END_S = 4.0  # for the feeds' last pictures at the end: above a feed's own FLUSH_S (2 s)


@dataclass(frozen=True)
class Open:
    path: str
    metadata: dict
    t0_monotonic: float | None = None  # the monotonic time of session t = 0, if known yet


@dataclass(frozen=True)
class SetClock:
    """The monotonic time of session t = 0, for the camera pictures (after Open)."""

    t0_monotonic: float


@dataclass(frozen=True)
class Opened:
    start_ns: int
    camera_host: str | None = None  # where camera feeds connect (camera_sink.py); None: nowhere
    camera_port: int = 0
    camera_token: str = ""
    priority: str = ""  # the writer's scheduling, for people (process_priority.py)


@dataclass(frozen=True)
class OpenFailed:
    kind: str  # "busy" (another recorder holds the file) or "os"
    errno: int | None
    strerror: str
    filename: str


@dataclass(frozen=True)
class Counts:
    """The writer's side of ChannelCounts, per topic, and the recorder's error."""

    written: dict
    dropped: dict
    received: dict
    error: str | None
    final: bool = False
    warning: str | None = None  # something the file lacks (it is whole): the replay index


def main(commands, data, status) -> None:
    """The child's entry point (spawned): commands and status are Connections, data the read
    end of a raw pipe (a Connection whose descriptor is read directly)."""
    follow_the_parent()
    from telesim_gui.core.recording.process_priority import raise_priority

    priority = raise_priority()  # before any thread starts: they inherit it
    try:
        request = commands.recv()
    except (EOFError, OSError):
        return  # the standby was never used: its parent closed
    if not isinstance(request, Open):
        return
    server = _sink_server()
    recorder = _open(request, status, server, priority)
    if recorder is None:
        if server is not None:
            server.close()
        return
    cameras = CameraIntake(recorder, request.t0_monotonic)
    try:
        _pump(data.fileno(), commands, server, cameras, status)
    finally:
        _last_commands(commands, cameras)  # a clock sent just before the end frame still counts
        if server is not None:  # what the feeds still have on their way, then no more
            cameras.take(server.finish(FEEDS_END_S))
            server.close()
        cameras.end()
        recorder.close()
        _send_counts(recorder, status, final=True)


def follow_the_parent() -> None:
    """Ctrl+C in a terminal, or a SIGTERM to the process group, reaches this child too; it must
    not end here (with a traceback, and the last values unwritten) but when its parent ends the
    recording — told so, or by its pipes' end of file however the parent ends."""
    for name in ("SIGINT", "SIGTERM"):
        with contextlib.suppress(AttributeError, ValueError, OSError):
            signal.signal(getattr(signal, name), signal.SIG_IGN)


def _sink_server():
    """The camera feeds' socket, or None where none can be made (the file is recorded anyway)."""
    from telesim_gui.core.recording.camera_sink import SinkServer

    try:
        return SinkServer()
    except OSError:
        return None


def _open(request: Open, status, server, priority: str = ""):
    from telesim_gui.core.recording.durable import RecordingBusy
    from telesim_gui.core.recording.recorder import SessionRecorder

    try:
        recorder = SessionRecorder(request.path, request.metadata, t0_monotonic=request.t0_monotonic)
    except RecordingBusy as exc:
        status.send(OpenFailed("busy", exc.errno, exc.strerror or str(exc), request.path))
        return None
    except OSError as exc:
        status.send(OpenFailed("os", exc.errno, exc.strerror or str(exc), request.path))
        return None
    if server is None:
        status.send(Opened(recorder.start_ns, priority=priority))
    else:
        status.send(Opened(recorder.start_ns, server.host, server.port, server.token, priority))
    return recorder


def _pump(fd: int, commands, server, cameras: CameraIntake, status) -> None:
    """Frames into record() until the end frame or end of file, camera pictures and the clock as
    they come; counts back every STATUS_S."""
    buffer = bytearray()
    last_status = time.monotonic()
    while True:
        waited = [fd, *([commands] if commands is not None else []), *(server.sockets() if server else [])]
        ready, _, _ = select.select(waited, [], [], STATUS_S)
        for source in ready:
            if source == fd:
                chunk = os.read(fd, READ_BYTES)
                if not chunk:
                    return  # the parent is gone: finish the file with what came
                buffer += chunk
                if _take_frames(buffer, cameras.recorder):
                    return
            elif source is commands:
                commands = _take_command(commands, cameras)
            else:
                cameras.take(server.read(source))
        if time.monotonic() - last_status >= STATUS_S:
            _send_counts(cameras.recorder, status)
            last_status = time.monotonic()


def _last_commands(commands, cameras: CameraIntake) -> None:
    """What the command pipe still holds, without waiting (its end of file: nothing)."""
    with contextlib.suppress(EOFError, OSError):
        while commands is not None and commands.poll(0):
            commands = _take_command(commands, cameras)


def _take_command(commands, cameras: CameraIntake):
    """One command (SetClock); None once the parent closed the command pipe."""
    try:
        command = commands.recv()
    except (EOFError, OSError):
        return None
    if isinstance(command, SetClock):
        cameras.set_clock(command.t0_monotonic)
    return commands


def _take_frames(buffer: bytearray, recorder) -> bool:
    """Record every whole frame in `buffer` (and remove it); True at the end frame."""
    while len(buffer) >= HEADER.size:
        (size,) = HEADER.unpack_from(buffer)
        if size == 0:
            return True
        if len(buffer) < HEADER.size + size:
            return False
        batch = pickle.loads(memoryview(buffer)[HEADER.size:HEADER.size + size])
        del buffer[:HEADER.size + size]
        for topic, t, value in batch:
            recorder.record(topic, t, value)
    return False


class CameraIntake:
    """Camera pictures into the recorder at session time: capture time minus the session's t0,
    held until t0 is known."""

    def __init__(self, recorder, t0_monotonic: float | None) -> None:
        self.recorder = recorder
        self.t0 = t0_monotonic
        self._held: collections.deque = collections.deque()
        self._held_bytes = 0

    def take(self, messages: list) -> None:
        from telesim_gui.core.recording.camera_channel import camera_topic
        from telesim_gui.core.recording.camera_sink import CameraAnnounced

        for message in messages:
            if isinstance(message, CameraAnnounced):
                self.recorder.describe_camera(camera_topic(message.label), message.metadata)
            else:
                self._frame(message)

    def set_clock(self, t0_monotonic: float) -> None:
        self.t0 = t0_monotonic
        held, self._held, self._held_bytes = self._held, collections.deque(), 0
        for frame in held:
            self._frame(frame)
        self.recorder.set_clock(t0_monotonic)

    def end(self) -> None:
        """The recording ends: pictures still waiting for a clock that never came are lost."""
        for frame in self._held:
            self.recorder.drop(_topic(frame))
        self._held.clear()

    def _frame(self, frame) -> None:
        if self.t0 is None:
            self._held.append(frame)
            self._held_bytes += len(frame.image.data)
            while self._held_bytes > HOLD_BYTES:
                oldest = self._held.popleft()
                self._held_bytes -= len(oldest.image.data)
                self.recorder.drop(_topic(oldest))
            return
        t = frame.t_monotonic - self.t0
        if t >= 0:  # taken before the session's t = 0: no part of it
            self.recorder.record(_topic(frame), t, frame.image)


def _topic(frame) -> str:
    from telesim_gui.core.recording.camera_channel import camera_topic

    return camera_topic(frame.image.frame_id)


def _send_counts(recorder, status, final: bool = False) -> None:
    counts = recorder.counts()
    message = Counts({k: c.written for k, c in counts.items()}, {k: c.dropped for k, c in counts.items()},
                     {k: c.received for k, c in counts.items()}, recorder.error, final, recorder.warning)
    if not final and not _room_for(status):
        # The parent has not read the last ones (`run` reads them at the end): a blocking send
        # would stop this pump, and with it the recording, until it does. It gets the next.
        return
    with contextlib.suppress(BrokenPipeError, OSError):  # the parent is gone; the file is what counts
        status.send(message)


def _room_for(status) -> bool:
    """The status pipe takes a small message now without blocking (a counts message is far
    below PIPE_BUF, which a writable pipe takes whole)."""
    try:
        _, writable, _ = select.select([], [status], [], 0)
    except (OSError, ValueError):
        return False
    return bool(writable)
