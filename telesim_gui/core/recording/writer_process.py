"""The recording's writer, in a process of its own: the child side of RecorderProcess.

It waits for one `Open` on its command pipe (so it can be started ahead of time, as a standby,
and a study phase's recording opens in milliseconds), opens a SessionRecorder, and then turns
the frames on its data pipe into `record()` calls. All the Python work of a recording — JSON,
compression, the MCAP chunks, fsync — happens here, under this process's own interpreter lock,
so none of it can stall the 500 Hz loop (see recorder_process.py for why that matters).

Data frames: a 4-byte little-endian length, then a pickled list of (topic, t, value). An empty
frame (length 0) ends the recording. End of file — the pipeline's process died, even by
SIGKILL — ends it too: what arrived is written and the file gets its summary.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import struct
import time
from dataclasses import dataclass

HEADER = struct.Struct("<I")
STATUS_S = 0.25  # how often the counts go back to the parent while recording
READ_BYTES = 1 << 20


@dataclass(frozen=True)
class Open:
    path: str
    metadata: dict


@dataclass(frozen=True)
class Opened:
    start_ns: int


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


def main(commands, data, status) -> None:
    """The child's entry point (spawned): commands and status are Connections, data the read
    end of a raw pipe (a Connection whose descriptor is read directly)."""
    try:
        request = commands.recv()
    except (EOFError, OSError):
        return  # the standby was never used: its parent closed
    if not isinstance(request, Open):
        return
    recorder = _open(request, status)
    if recorder is None:
        return
    try:
        _pump(data.fileno(), recorder, status)
    finally:
        recorder.close()
        _send_counts(recorder, status, final=True)


def _open(request: Open, status):
    from telesim_gui.core.recording.durable import RecordingBusy
    from telesim_gui.core.recording.recorder import SessionRecorder

    try:
        recorder = SessionRecorder(request.path, request.metadata)
    except RecordingBusy as exc:
        status.send(OpenFailed("busy", exc.errno, exc.strerror or str(exc), request.path))
        return None
    except OSError as exc:
        status.send(OpenFailed("os", exc.errno, exc.strerror or str(exc), request.path))
        return None
    status.send(Opened(recorder.start_ns))
    return recorder


def _pump(fd: int, recorder, status) -> None:
    """Frames into record() until the end frame or end of file; counts back every STATUS_S."""
    buffer = bytearray()
    last_status = time.monotonic()
    while True:
        ready, _, _ = select.select([fd], [], [], STATUS_S)
        if ready:
            chunk = os.read(fd, READ_BYTES)
            if not chunk:
                return  # the parent is gone: finish the file with what came
            buffer += chunk
            if _take_frames(buffer, recorder):
                return
        if time.monotonic() - last_status >= STATUS_S:
            _send_counts(recorder, status)
            last_status = time.monotonic()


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


def _send_counts(recorder, status, final: bool = False) -> None:
    counts = recorder.counts()
    message = Counts({k: c.written for k, c in counts.items()}, {k: c.dropped for k, c in counts.items()},
                     {k: c.received for k, c in counts.items()}, recorder.error, final)
    with contextlib.suppress(BrokenPipeError, OSError):  # the parent is gone; the file is what counts
        status.send(message)
