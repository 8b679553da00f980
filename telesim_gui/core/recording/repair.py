"""Mending a recording its process could not close: `telesim-gui recording repair FILE`, and
replay before it reads such a file (timeline.py).

A killed recorder leaves a file ending in the provisional Footer of its last checkpoint — whole,
but with no summary, so readers must scan it and cannot seek — or, after a kill inside a write or
a power cut, a file ending inside a record. Repair reads it front to back, keeps every chunk whose
CRC checks (a damaged chunk in the middle is skipped, the cut record at the end dropped) and
writes them again, in the same order, with a fresh summary: chunk indexes, statistics, the
schemas and channels. The new file is written beside the old one and replaces it only once it is
whole on disk, so an interrupted repair loses nothing. A file that already has its summary is
left alone, and one another process is still recording is refused (it holds the file's lock).

The repaired file gets the replay index a closed recording carries (replay_index.py), built from
the messages kept as replay's own reading of an index-less file builds it (timeline.py), so it
opens at once next time instead of being read message by message. A message that cannot be
decoded leaves the file without an index (replay then reads it the slow way), never unrepaired.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import Writer

from telesim_gui.core.recording.durable import RecordingBusy, lock_exclusive
from telesim_gui.core.recording.reader import CUT, RecordingUnreadable
from telesim_gui.core.recording.recorder import CHUNK_BYTES, compression_type
from telesim_gui.core.recording.replay_index import (
    INDEX_MEDIA_TYPE,
    INDEX_NAME,
    ReplayTables,
    camera_label,
    to_bytes,
)


@dataclass(frozen=True)
class RepairResult:
    path: Path  # the repaired file (the original, or --out)
    repaired: bool  # False: it had its summary and was left alone
    messages: int = 0
    first_s: float = 0.0  # session times (s since the recording began) of the messages kept
    last_s: float = 0.0
    dropped_bytes: int = 0  # the unreadable tail
    skipped_chunks: int = 0  # damaged chunks before it
    indexed: bool = False  # the replay index is attached

    def line(self) -> str:
        if not self.repaired:
            return f"{self.path}: complete (it has its summary); nothing to repair"
        skipped = f", {self.skipped_chunks} damaged chunk(s) skipped" if self.skipped_chunks else ""
        tail = f", the unreadable last {self.dropped_bytes} bytes dropped" if self.dropped_bytes else ""
        index = " and its replay index" if self.indexed else " (no replay index: nothing to replay in it)"
        return (f"{self.path}: repaired: {self.messages} messages from {self.first_s:.2f} s to "
                f"{self.last_s:.2f} s, with a fresh summary{index}{skipped}{tail}")


def has_summary(path: Path | str) -> bool:
    """Whether the file ends in a Footer that points to a summary (the recorder closed it)."""
    try:
        with open(path, "rb") as fh:
            return SeekingReader(fh).get_summary() is not None
    except (*CUT, OSError):
        return False


def repair(path: Path | str, out: Path | str | None = None) -> RepairResult:
    """Rewrite `path` with a fresh summary, in place or to `out`. RecordingUnreadable (a
    ValueError) for a file that is not an MCAP recording or cannot be read, durable.RecordingBusy
    (an OSError) for one being recorded, OSError when the new file cannot be written."""
    path = Path(path)
    target = Path(out) if out is not None else path
    try:
        fh = path.open("rb")
    except OSError as exc:
        raise RecordingUnreadable(f"{path}: cannot be read ({exc.strerror})") from exc
    with fh:
        if not fh.read(8).startswith(b"\x89MCAP"):
            raise RecordingUnreadable(f"{path}: not an MCAP recording")
        # A live recorder holds the file's exclusive lock (durable.py): repairing under it would
        # destroy what it is writing. Holding the lock also keeps a new recorder out meanwhile.
        lock_exclusive(fh.fileno(), path)
        if has_summary(path):
            return RepairResult(path, repaired=False)
        fh.seek(0)
        temporary = target.with_name(f".{target.name}.repairing-{os.getpid()}")
        try:
            result = _rewrite(fh, path.stat().st_size, temporary)
            os.replace(temporary, target)  # the old file stays until the new one is whole
        finally:
            with contextlib.suppress(OSError):
                temporary.unlink()
    return RepairResult(target, True, *result)


def _rewrite(fh, size: int, temporary: Path) -> tuple:
    copier = _Copier()
    good_end = 8  # after the magic
    records = StreamReader(fh, emit_chunks=True, record_size_limit=size).records
    with temporary.open("wb") as dest:
        writer = None
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except CUT:
                break  # the cut record at the end: everything before it was whole
            good_end = fh.tell()
            if isinstance(record, Header):
                writer = _start(dest, record)
                continue
            if writer is None:  # the Header is the first record of every MCAP file
                writer = _start(dest, Header(profile="", library=""))
            if isinstance(record, Footer):
                good_end = size  # only the closing magic follows
                break
            copier.take(writer, record)
        if writer is None:
            writer = _start(dest, Header(profile="", library=""))
        copier.attach_index(writer)
        writer.finish()
        dest.flush()
        os.fsync(dest.fileno())
    return copier.result(max(size - good_end, 0))


def _start(dest, header: Header) -> Writer:
    writer = Writer(dest, chunk_size=CHUNK_BYTES, compression=compression_type())
    writer.start(profile=header.profile, library=header.library or "telesim-gui repair")
    return writer


class _Copier:
    """Carries records into the new file, giving schemas and channels the ids the writer hands
    out (a writer numbers them itself) and counting what it kept."""

    def __init__(self) -> None:
        self.schemas: dict[int, int] = {0: 0}  # old id -> new id (0: no schema)
        self.channels: dict[int, int] = {}
        self.messages = self.skipped = 0
        self.first_ns = self.last_ns = None
        self.start_ns = 0
        self.topics: dict[int, str] = {}  # old channel id -> topic
        self.index = _IndexFeed()
        self.indexed = False

    def take(self, writer: Writer, record) -> None:
        if isinstance(record, Chunk):
            try:
                inner = breakup_chunk(record, validate_crc=True)
            except CUT:  # a CRC mismatch, or a chunk that will not decompress
                self.skipped += 1
                return
            for r in inner:
                self.take(writer, r)
        elif isinstance(record, Schema) and record.id not in self.schemas:
            self.schemas[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel) and record.id not in self.channels:
            self.channels[record.id] = writer.register_channel(
                record.topic, record.message_encoding, self.schemas.get(record.schema_id, 0), record.metadata)
            self.topics[record.id] = record.topic
        elif isinstance(record, Message) and record.channel_id in self.channels:
            writer.add_message(self.channels[record.channel_id], record.log_time, record.data,
                               record.publish_time, record.sequence)
            self.messages += 1
            self.first_ns = record.log_time if self.first_ns is None else min(self.first_ns, record.log_time)
            self.last_ns = record.log_time if self.last_ns is None else max(self.last_ns, record.log_time)
            self.index.take(self.topics[record.channel_id], record, self.start_ns)
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, record.metadata)
            if record.name == "recording":
                with contextlib.suppress(ValueError):
                    self.start_ns = int(record.metadata.get("start_ns", 0))
        elif isinstance(record, Attachment) and record.name != INDEX_NAME:  # a fresh one is attached
            writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)

    def attach_index(self, writer: Writer) -> None:
        blob = self.index.finish()
        if blob is not None:
            writer.flush()  # the last chunk first: the index follows every message it indexes
            now = time.time_ns()
            writer.add_attachment(now, now, INDEX_NAME, INDEX_MEDIA_TYPE, blob)
            self.indexed = True

    def result(self, dropped_bytes: int) -> tuple:
        first = 0.0 if self.first_ns is None else (self.first_ns - self.start_ns) / 1e9
        last = 0.0 if self.last_ns is None else (self.last_ns - self.start_ns) / 1e9
        return self.messages, first, last, dropped_bytes, self.skipped, self.indexed


class _IndexFeed:
    """The messages kept, decoded into the replay index's tables as replay reads an index-less
    file (timeline.py); given up at the first message that does not decode."""

    def __init__(self) -> None:
        from telesim_gui.core.recording.timeline import _scan_takes  # timeline imports this module

        self.tables: ReplayTables | None = ReplayTables()
        self.takes = _scan_takes(self.tables)

    def take(self, topic: str, message: Message, start_ns: int) -> None:
        if self.tables is None:
            return
        if camera_label(topic) is not None:
            self.tables.frame(topic, message.log_time - start_ns)
            return
        take = self.takes.get(topic)
        if take is None:
            return
        from telesim_gui.core.recording.channels import CHANNELS
        from telesim_gui.core.recording.reader import Recorded

        t = (message.log_time - start_ns) / 1e9
        try:
            take(Recorded(topic, t, message.sequence, CHANNELS[topic].decode(json.loads(message.data), t)))
        except Exception:  # noqa: BLE001 - an undecodable message: no index, the file still mended
            self.tables = None

    def finish(self) -> bytes | None:
        if self.tables is None:
            return None
        data = self.tables.finish()
        return to_bytes(data) if len(data.arrays["command_t"]) else None


def mend_for_replay(path: Path | str) -> str | None:
    """Before replay reads `path`: repair it in place if its process was killed (no summary).
    A sentence for the window saying what was done, or why it could not be; None when there was
    nothing to do (or the file is not a recording at all: the reader says so in its own words)."""
    if has_summary(path):
        return None
    try:
        result = repair(path)
    except RecordingUnreadable:
        return None
    except RecordingBusy:
        return f"{path}: still being recorded; replaying what is on disk so far"
    except OSError as exc:
        return (f"{path}: the recording was not closed and cannot be repaired here "
                f"({exc.strerror or exc}); replaying what could be read")
    if not result.repaired:
        return None
    lost = ", its cut end dropped" if result.dropped_bytes or result.skipped_chunks else ""
    return (f"{path}: the recording was not closed (its process was killed?); repaired with a fresh "
            f"summary, {result.last_s:.1f} s kept{lost}")
