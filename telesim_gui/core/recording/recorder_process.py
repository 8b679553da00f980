"""RecorderProcess: a SessionRecorder whose writing happens in a process of its own.

Why: the 500 Hz loop runs at real-time priority, but it shares its process's interpreter lock
with every other thread there. The in-process recorder's writer thread runs at ordinary
priority and does a lot of Python (JSON, compression); when the kernel preempts it while it
holds the lock, the loop waits for it until it is scheduled again (priority inversion).
Measured with two busy processes per core beside the run: 317–343 Hz with the recording
against ~480 Hz without. Here the loop's side does no encoding and starts no thread: record()
appends to a deque; every PUMP_S the caller that finds the pump free pickles what is waiting
into one frame and hands it to a non-blocking pipe. The writer process (writer_process.py) does
the rest under its own lock.

Nothing ever waits on the loop's side: a pipe that is full keeps the frame in `pending` (up to
MAX_PENDING bytes, then values are dropped and counted); a writer that died makes every later
value a counted drop and `error` says so. The writer finishes the file even when this process
is killed (it reads end of file).

Same interface as SessionRecorder: record(), counts(), totals(), summary(), close(), error.
Besides, `camera_sink` says where camera feeds (camera_feed.py) send their pictures straight to
the writer process, and `set_clock()` gives it the session's clock for them after the open.
"""

from __future__ import annotations

import collections
import contextlib
import os
import pickle
import threading
import time
from pathlib import Path
from typing import Any

from telesim_gui.core.recording.camera_sink import CameraSink
from telesim_gui.core.recording.channels import CHANNELS
from telesim_gui.core.recording.durable import RecordingBusy
from telesim_gui.core.recording.recorder import (
    QUEUE_SIZE,
    ChannelCounts,
    RecorderFigures,
    SessionRecorder,
)
from telesim_gui.core.recording.writer_process import (
    HEADER,
    Counts,
    Open,
    Opened,
    OpenFailed,
    SetClock,
)
from telesim_gui.core.recording.writer_start import (
    WriterHandle,
    process_recording_available,
    start_writer,
)

PUMP_S = 0.004  # a frame every other cycle at most: one pickle call, one write
PUMP_ITEMS = 256  # or sooner, when this many wait
MAX_PENDING = 64 << 20  # bytes the pipe has not taken yet: ~a minute of a full-rate session
OPEN_TIMEOUT_S = 60.0  # a cold start (spawn, imports) takes ~1 s here; a loaded machine more


class RecorderProcess(RecorderFigures):
    """One MCAP file written by a writer process. `record()` from any thread; `close()` once."""

    def __init__(self, path: Path | str, metadata: dict[str, str] | None = None, *,
                 writer: WriterHandle | None = None, open_timeout: float = OPEN_TIMEOUT_S,
                 t0_monotonic: float | None = None) -> None:
        """OSError if the file cannot be created (RecordingBusy if another recorder has it).
        `t0_monotonic`: the monotonic time of session t = 0 (the runner's `started_at`), which
        turns camera pictures' capture times into session time; or later, set_clock()."""
        self.path = path
        self.t0_monotonic = t0_monotonic
        self._sink: Opened | None = None
        self._writer = writer if writer is not None else start_writer()
        self._writer.commands.send(Open(str(path), dict(metadata or {}), t0_monotonic))
        self.start_ns = self._await_open(open_timeout)
        self._inbox: collections.deque = collections.deque()
        self._pending = bytearray()
        self._last_pump = time.monotonic()
        self._pump_lock = threading.Lock()  # tried, never waited for, on the loop's side
        self._count_lock = threading.Lock()
        self._received = dict.fromkeys(CHANNELS, 0)
        self._dropped = dict.fromkeys(CHANNELS, 0)  # on this side: full, closed, writer gone
        self._child = Counts({}, {}, {}, None)
        self._local_error: str | None = None
        self._closed = False

    def _await_open(self, timeout: float) -> int:
        status = self._writer.status
        if not status.poll(timeout):
            self._writer.kill()
            raise OSError(None, "the recording's writer process did not start", str(self.path))
        try:
            answer = status.recv()
        except (EOFError, OSError):
            answer = None
        if isinstance(answer, Opened):
            self._sink = answer
            return answer.start_ns
        self._writer.kill()
        if isinstance(answer, OpenFailed) and answer.kind == "busy":
            raise RecordingBusy(self.path)
        if isinstance(answer, OpenFailed):
            raise OSError(answer.errno, answer.strerror, answer.filename)
        raise OSError(None, "the recording's writer process stopped before opening it", str(self.path))

    # --- the producers' side ---------------------------------------------------------------------
    def record(self, topic: str, t: float, value: Any) -> bool:
        """Queue `value` for `topic` at session time `t` (s). Never blocks; False if dropped."""
        if self._closed or self._local_error is not None or len(self._inbox) >= QUEUE_SIZE:
            with self._count_lock:
                self._dropped[topic] += 1
                self._received[topic] += 1
            return False
        self._inbox.append((topic, t, value))
        if (len(self._inbox) >= PUMP_ITEMS or time.monotonic() - self._last_pump >= PUMP_S) \
                and self._pump_lock.acquire(blocking=False):
            try:
                self._pump()
            finally:
                self._pump_lock.release()
        return True

    def _pump(self) -> None:
        """What waits, as one frame, into the pipe as far as it takes it. Under the pump lock."""
        self._last_pump = time.monotonic()
        inbox, batch = self._inbox, []
        for _ in range(len(inbox)):
            batch.append(inbox.popleft())
        if batch:
            self._frame(batch)
        self._write_pending()

    def _frame(self, batch: list) -> None:
        counts: dict[str, int] = collections.Counter(topic for topic, _, _ in batch)
        too_much = self._local_error is not None or len(self._pending) > MAX_PENDING
        if not too_much:
            data = pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)
            self._pending += HEADER.pack(len(data))
            self._pending += data
        with self._count_lock:
            for topic, n in counts.items():
                self._received[topic] += n
                if too_much:
                    self._dropped[topic] += n

    def _write_pending(self) -> None:
        if not self._pending or self._local_error is not None:
            return
        try:
            written = os.write(self._writer.data_fd, self._pending)
        except BlockingIOError:
            return  # the pipe is full: the writer is behind, keep it for the next pump
        except OSError as exc:  # the writer is gone (EPIPE): what it did not take is lost
            self._writer_lost(f"the recording's writer stopped ({exc.strerror})")
            return
        del self._pending[:written]

    def _writer_lost(self, why: str) -> None:
        self._local_error = self._local_error or why
        self._pending.clear()

    @property
    def writer_priority(self) -> str:
        """How the writer process is scheduled, for people ("nice -10"; process_priority.py)."""
        return self._sink.priority if self._sink is not None else ""

    # --- cameras -----------------------------------------------------------------------------
    @property
    def camera_sink(self) -> CameraSink | None:
        """Where camera feeds send pictures to this recording's writer; None if it has no socket."""
        opened = self._sink
        if opened is None or opened.camera_host is None:
            return None
        return CameraSink(opened.camera_host, opened.camera_port, opened.camera_token, self.t0_monotonic)

    def set_clock(self, t0_monotonic: float) -> None:
        """The monotonic time of session t = 0, once known (`run`: when its loop has started).
        One small message on the command pipe; call it from one thread."""
        self.t0_monotonic = t0_monotonic
        if not self._closed:
            with contextlib.suppress(OSError, ValueError):  # a writer gone is said by `error`
                self._writer.commands.send(SetClock(t0_monotonic))

    # --- status ------------------------------------------------------------------------------
    def _read_status(self) -> bool:
        """The counts the writer sent; False once its status pipe has ended (the writer is gone)."""
        status = self._writer.status
        try:
            while status.poll():
                message = status.recv()
                if isinstance(message, Counts):
                    self._child = message
        except (EOFError, OSError):
            if not self._child.final and not self._closed:
                self._writer_lost("the recording's writer process stopped")
            return False
        return True

    @property
    def error(self) -> str | None:
        with self._count_lock:
            self._read_status()
        return self._child.error or self._local_error

    @property
    def warning(self) -> str | None:
        with self._count_lock:
            self._read_status()
        return self._child.warning

    def counts(self) -> dict[str, ChannelCounts]:
        """Per channel, then per camera: a camera's pictures reach the writer without passing
        here, so its counts are the writer's."""
        with self._count_lock:
            self._read_status()
            child = self._child
            counts = {topic: ChannelCounts(self._received[topic], child.written.get(topic, 0),
                                           self._dropped[topic] + child.dropped.get(topic, 0))
                      for topic in CHANNELS}
            for topic, received in child.received.items():
                if topic not in counts:
                    counts[topic] = ChannelCounts(received, child.written.get(topic, 0), child.dropped.get(topic, 0))
            return counts

    @property
    def queued(self) -> int:
        """Values not yet handed to the writer process (a health figure)."""
        return len(self._inbox)

    # --- the end -----------------------------------------------------------------------------
    def close(self, timeout: float = 30.0) -> None:
        """Hand over what is queued, end the file (its summary written), wait for the writer.
        Safe to call twice."""
        if self._closed:
            return
        deadline = time.monotonic() + timeout
        with self._pump_lock:  # the last values in, then no more (record() drops from here on)
            self._closed = True
            self._pump()
            if self._local_error is None:
                self._pending += HEADER.pack(0)  # the end frame
                self._drain(deadline)
        self._await_final(deadline)
        self._writer.finish(max(deadline - time.monotonic(), 0.5))

    def _drain(self, deadline: float) -> None:
        while self._pending and self._local_error is None and time.monotonic() < deadline:
            self._write_pending()
            if self._pending:
                time.sleep(0.002)
        if self._pending and self._local_error is None:
            self._writer_lost("the recording's writer did not take the last values in time")

    def _await_final(self, deadline: float) -> None:
        while not self._child.final and time.monotonic() < deadline:
            if not self._writer.status.poll(min(max(deadline - time.monotonic(), 0.0), 0.25)):
                if not self._writer.alive():
                    break
                continue
            with self._count_lock:
                if not self._read_status():
                    break  # its pipe ended: no final counts will come (a pipe at its end polls ready)
        with self._count_lock:
            self._read_status()
            if not self._child.final:
                self._local_error = self._local_error or "the recording's writer did not finish the file"

    def __enter__(self) -> RecorderProcess:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def open_session_recorder(path: Path | str, metadata: dict[str, str] | None = None, *,
                          t0_monotonic: float | None = None):
    """The session's recorder: written in a process of its own where that is possible, else
    in this one (which records no cameras: its `camera_sink` is None). OSError (RecordingBusy)
    if the file cannot be created. `t0_monotonic`: as RecorderProcess takes it."""
    if process_recording_available() and isinstance(path, Path | str):
        return RecorderProcess(path, metadata, t0_monotonic=t0_monotonic)
    return SessionRecorder(path, metadata, t0_monotonic=t0_monotonic)
