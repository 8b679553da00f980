"""SessionRecorder: every channel of a session into one MCAP file, written off the caller's thread.

The 500 Hz pipeline hands values to `record()`, which only counts them and puts them on a
bounded queue — it never waits: when the queue is full the value is dropped and counted. A
background thread takes the queue in batches, turns the values into JSON and writes them.

Sizing: a full-rate session is ~2,000 messages a second (sample, target, command and timing each
cycle at 500 Hz); the writer keeps up with several times that (see the notes' measurement), so the
queue only has to ride out a stall of the disk or the writer: 60,000 values is 30 s of one, a few
tens of MB at most. The chunk in progress is closed every FLUSH_S of wall time (and whenever it
passes CHUNK_BYTES), and a file recorder then checkpoints (durable.py): the file on disk is a
whole MCAP file ending in a Footer, fsynced. So a kill or a power cut loses at most what was
queued and the chunk since the last checkpoint — about FLUSH_S — and leaves a file every MCAP
reader opens; close() writes the summary.
"""

from __future__ import annotations

import importlib.util
import json
import os
import queue
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from mcap.writer import CompressionType, Writer

from telesim_gui.core.recording.channels import CHANNELS, json_safe
from telesim_gui.core.recording.durable import CheckpointFile
from telesim_gui.core.recording.schemas import schema_bytes

QUEUE_SIZE = 60_000
BATCH = 1024  # values written per wake-up of the writer thread, at most
FLUSH_S = 0.5
CHUNK_BYTES = 256 * 1024  # ~0.5 s of a full-rate session, uncompressed
PROFILE = "telesim"
_STOP = object()


def compression_type() -> CompressionType:
    """zstd, else lz4, else none: whichever the installed mcap can actually use."""
    if importlib.util.find_spec("zstandard") is not None:
        return CompressionType.ZSTD
    if importlib.util.find_spec("lz4") is not None:
        return CompressionType.LZ4
    return CompressionType.NONE


@dataclass(frozen=True)
class ChannelCounts:
    received: int = 0  # handed to record()
    written: int = 0  # in the file (in a chunk, or in the chunk in progress)
    dropped: int = 0  # not written: the queue was full, or the writer had failed

    @property
    def pending(self) -> int:
        return self.received - self.written - self.dropped


class RecorderFigures:
    """What both recorders (this one and recorder_process.RecorderProcess) say of their counts;
    each gives `counts()` and `path`."""

    def totals(self) -> ChannelCounts:
        per = self.counts().values()
        return ChannelCounts(sum(c.received for c in per), sum(c.written for c in per), sum(c.dropped for c in per))

    def summary(self) -> str:
        """One line for people: received, written, dropped, and the busy channels."""
        total = self.totals()
        busy = ", ".join(f"{topic} {c.written}" for topic, c in self.counts().items() if c.received)
        return (f"recorded {total.written} of {total.received} messages to {self.path} "
                f"({total.dropped} dropped){': ' + busy if busy else ''}")


class SessionRecorder(RecorderFigures):
    """One MCAP file. `record()` from any thread; `close()` once, from the owner.

    Raises OSError from the constructor if the file cannot be created.
    """

    def __init__(self, path: Path | str | BinaryIO, metadata: dict[str, str] | None = None, *,
                 queue_size: int = QUEUE_SIZE, clock_ns=time.time_ns) -> None:
        self.path = path if isinstance(path, Path | str) else getattr(path, "name", "<stream>")
        if isinstance(path, Path | str) and _a_file(path):
            self._stream = CheckpointFile(path)  # raises OSError (RecordingBusy: being recorded)
        else:
            # MCAP is append-only, but the writer asks tell() for its summary's offsets; a pipe (a
            # recording streamed to another program) cannot seek, so its bytes are counted instead.
            stream = open(path, "wb") if isinstance(path, Path | str) else path  # noqa: SIM115
            self._stream = stream if _seekable(stream) else _CountingStream(stream)
        self.start_ns = clock_ns()
        self._writer = Writer(self._stream, chunk_size=CHUNK_BYTES, compression=compression_type())
        self._writer.start(profile=PROFILE, library="telesim-gui")
        self._channel_ids: dict[str, int] = {}
        for topic, channel in CHANNELS.items():
            schema_id = self._writer.register_schema(channel.schema["title"], "jsonschema",
                                                     schema_bytes(channel.schema))
            self._channel_ids[topic] = self._writer.register_channel(topic, "json", schema_id)
        # Outside any chunk, so even a file cut in its first chunk says when it began.
        self._writer.add_metadata("recording", {"start_ns": str(self.start_ns), **(metadata or {})})
        self._writer.flush()
        try:
            self._checkpoint()  # a kill from here on leaves a readable (if empty) recording
        except OSError:
            self._stream.close()
            raise
        self._queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self._lock = threading.Lock()  # the producers' counters: record() may come from several threads
        self._received = dict.fromkeys(CHANNELS, 0)
        self._dropped = dict.fromkeys(CHANNELS, 0)
        self._written = dict.fromkeys(CHANNELS, 0)  # the writer thread's alone
        self.error: str | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="session-recorder", daemon=True)
        self._thread.start()

    # --- the producers' side ---------------------------------------------------------------------
    def record(self, topic: str, t: float, value: Any) -> bool:
        """Queue `value` for `topic` at session time `t` (s). Never blocks; False if dropped."""
        with self._lock:
            sequence = self._received[topic]
            self._received[topic] = sequence + 1
            if self.error is None and not self._closed:
                try:
                    self._queue.put_nowait((topic, sequence, t, value))
                    return True
                except queue.Full:
                    pass
            self._dropped[topic] += 1
            return False

    def counts(self) -> dict[str, ChannelCounts]:
        with self._lock:
            return {topic: ChannelCounts(self._received[topic], self._written[topic], self._dropped[topic])
                    for topic in CHANNELS}


    @property
    def queued(self) -> int:
        """Values waiting for the writer thread (a health figure: near the queue size, drops follow)."""
        return self._queue.qsize()


    def close(self, timeout: float = 30.0) -> None:
        """Write what is queued, then the MCAP summary, and close the file. Safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        deadline = time.monotonic() + timeout
        while self._thread.is_alive() and time.monotonic() < deadline:
            try:
                self._queue.put(_STOP, timeout=0.1)
                break
            except queue.Full:
                continue
        self._thread.join(max(deadline - time.monotonic(), 0.0))

    def __enter__(self) -> SessionRecorder:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    # --- the writer thread -----------------------------------------------------------------------
    def _run(self) -> None:
        last_flush = time.monotonic()
        stopping = False
        try:
            while not stopping:
                try:
                    batch = [self._queue.get(timeout=FLUSH_S)]
                except queue.Empty:
                    batch = []
                while len(batch) < BATCH:
                    try:
                        batch.append(self._queue.get_nowait())
                    except queue.Empty:
                        break
                stopping = self._write(batch)
                if time.monotonic() - last_flush >= FLUSH_S:
                    self._writer.flush()  # closes the chunk in progress: what a crash keeps
                    self._checkpoint()
                    last_flush = time.monotonic()
            self._writer.finish()
            if isinstance(self._stream, CheckpointFile):
                self._stream.finish()
        except Exception as exc:  # a full disk, a vanished drive: say so, count the rest as dropped
            with self._lock:
                self.error = f"{type(exc).__name__}: {exc}"
                self._drain_as_dropped()
        finally:
            try:
                self._stream.close()
            except OSError as exc:
                self.error = self.error or f"{type(exc).__name__}: {exc}"

    def _checkpoint(self) -> None:
        if isinstance(self._stream, CheckpointFile):
            self._stream.checkpoint()  # on disk and fsynced, ending in a Footer

    def _write(self, batch: list) -> bool:
        """Write one batch; True if it held the stop marker. If writing fails, what of the batch
        was not written is counted as dropped before the error goes up."""
        stop = False
        written: dict[str, int] = {}
        add, start_ns, ids, dumps = self._writer.add_message, self.start_ns, self._channel_ids, json.dumps
        done = 0
        try:
            for item in batch:
                if item is not _STOP:
                    topic, sequence, t, value = item
                    log_ns = start_ns + int(round(t * 1e9))
                    payload = CHANNELS[topic].encode(value, log_ns)
                    try:
                        text = dumps(payload, separators=(",", ":"), allow_nan=False)
                    except ValueError:  # a NaN somewhere: rare, so only then the slower pass
                        text = dumps(json_safe(payload), separators=(",", ":"))
                    data = text.encode()
                    add(ids[topic], log_ns, data, log_ns, sequence)
                    written[topic] = written.get(topic, 0) + 1
                else:
                    stop = True
                done += 1
        finally:
            with self._lock:
                for topic, n in written.items():
                    self._written[topic] += n
                for item in batch[done:]:  # empty unless writing failed
                    if item is not _STOP:
                        self._dropped[item[0]] += 1
        return stop

    def _drain_as_dropped(self) -> None:
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            if item is not _STOP:
                self._dropped[item[0]] += 1


def _a_file(path: Path | str) -> bool:
    """A regular file, or one yet to be made: checkpoints rewrite its end. A FIFO or a device
    (a recording streamed to another program) is written straight through instead."""
    return not os.path.exists(path) or os.path.isfile(path)


def _seekable(stream) -> bool:
    try:
        return bool(stream.seekable())
    except (AttributeError, OSError, ValueError):
        return False


class _CountingStream:
    """A write-only stream that knows its position by counting what was written to it."""

    def __init__(self, stream) -> None:
        self._stream = stream
        self._written = 0
        self.name = getattr(stream, "name", "<stream>")

    def write(self, data) -> int:
        n = self._stream.write(data)
        self._written += len(data) if n is None else n
        return len(data) if n is None else n

    def tell(self) -> int:
        return self._written

    def flush(self) -> None:
        self._stream.flush()

    def close(self) -> None:
        self._stream.close()

    def seekable(self) -> bool:
        return False
