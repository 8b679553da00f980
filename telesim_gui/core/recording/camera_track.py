"""The cameras of a recording, for replay: each camera's frame times, and the frame at a time.

A 10-minute session with two cameras is ~1.5 GB, nearly all of it JPEG: replay never reads the
frames up front. `CameraTrack.times` comes from the recording's replay index, or — a file
without one — from the MCAP message indexes of that camera's channel (one small read per
chunk); `frame_at(t)` finds the last frame at or before t there and reads only the chunk that
holds it, through one open file per recording (`ChunkReader`, which keeps the last few chunks
it decompressed: playing on reads each chunk once). A file with no summary at all (its
recorder was killed and it could not be repaired) is scanned once, the first time its cameras
are asked for, the frames' chunks noted as it goes.

A camera message (foxglove.CompressedImage, JSON): {"timestamp", "frame_id", "data": base64 of
the JPEG, "format": "jpeg"}; its log time is the frame's session time.
"""

from __future__ import annotations

import base64
import binascii
import json
import struct
import threading
import zlib
from collections import OrderedDict
from pathlib import Path

import numpy as np
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from telesim_gui.core.recording.mcap_summary import RECORD, ChunkTable, FileSummary
from telesim_gui.core.recording.reader import CUT
from telesim_gui.core.recording.replay_index import camera_label

CAMERA_SCHEMA = "foxglove.CompressedImage"
CACHED_CHUNKS = 8  # two cameras' frames of ~0.5 s of session
CHUNK_HEAD = struct.Struct("<QQQI")  # start time, end time, uncompressed size, uncompressed crc
MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel, sequence, log time, publish time
INDEX_HEAD = struct.Struct("<BQHI")  # MessageIndex: opcode, length, channel, records' bytes


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "zstd":
        import zstandard

        return zstandard.decompress(data, size)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    if compression == "":
        return data
    raise ValueError(f"chunk compression {compression!r} is not one this reader knows")


def _camera_messages(records: bytes, wanted: set[int]) -> dict[tuple[int, int], bytes]:
    """The messages of the `wanted` channels in a chunk's records, by (channel, log time)."""
    out, at, n = {}, 0, len(records)
    while at + RECORD.size <= n:
        opcode, length = RECORD.unpack_from(records, at)
        body = at + RECORD.size
        if opcode == Opcode.MESSAGE:
            channel, _, log_time, _ = MESSAGE_HEAD.unpack_from(records, body)
            if channel in wanted:
                out[(channel, log_time)] = records[body + MESSAGE_HEAD.size:body + length]
        at = body + length
    return out


class ChunkReader:
    """One open file and the chunks read last; thread-safe (a lock: one reader at a time)."""

    def __init__(self, path: Path, chunks: ChunkTable, channels: set[int]) -> None:
        self.path = path
        self.chunks = chunks
        self.channels = channels
        self._fh = None
        self._cache: OrderedDict[int, dict] = OrderedDict()
        self._lock = threading.Lock()
        self.chunks_read = 0  # a figure for the measurement: how many chunks a replay decompressed
        self.damaged_chunks = 0  # chunks that would not decompress or failed their checksum: not shown

    def message(self, channel: int, log_time: int) -> bytes | None:
        """The data of the message on `channel` logged at `log_time`, or None if no chunk that
        may hold it does (or the one that does is damaged)."""
        with self._lock:
            for row in self._candidates(channel, log_time):
                data = self._chunk(int(row)).get((channel, log_time))
                if data is not None:
                    return data
        return None

    def _candidates(self, channel: int, log_time: int) -> np.ndarray:
        c = self.chunks
        indexed = c.message_indexes.get(channel)  # none: a writer without message indexes
        rows = indexed[0] if indexed is not None else np.arange(len(c.offset))
        hit = (c.start_ns[rows] <= log_time) & (c.end_ns[rows] >= log_time)
        return rows[hit]

    def _chunk(self, row: int) -> dict:
        cached = self._cache.get(row)
        if cached is not None:
            self._cache.move_to_end(row)
            return cached
        messages = self._read_chunk(row)
        self._cache[row] = messages
        if len(self._cache) > CACHED_CHUNKS:
            self._cache.popitem(last=False)
        return messages

    def _read_chunk(self, row: int) -> dict:
        if self._fh is None:
            self._fh = self.path.open("rb")
        self._fh.seek(int(self.chunks.offset[row]))
        record = self._fh.read(int(self.chunks.length[row]))
        self.chunks_read += 1
        try:
            if record[0] != Opcode.CHUNK:  # the summary points at a chunk: this one is damaged
                self.damaged_chunks += 1
                return {}
            at = RECORD.size
            _, _, size, crc = CHUNK_HEAD.unpack_from(record, at)
            at += CHUNK_HEAD.size
            (n,) = struct.unpack_from("<I", record, at)
            compression = record[at + 4:at + 4 + n].decode()
            at += 4 + n
            (data_size,) = struct.unpack_from("<Q", record, at)
            records = _decompress(compression, record[at + 8:at + 8 + data_size], size)
            if crc and zlib.crc32(records) != crc:
                self.damaged_chunks += 1
                return {}  # damaged on disk: its frames are not shown
            return _camera_messages(records, self.channels)
        except (*CUT, IndexError, UnicodeDecodeError):  # CUT holds the decompressors' own errors
            self.damaged_chunks += 1
            return {}  # a chunk that will not decompress: the same

    def close(self) -> None:
        with self._lock:
            if self._fh is not None:
                self._fh.close()
                self._fh = None
            self._cache.clear()


def jpeg_of(message: bytes) -> bytes | None:
    """The picture a camera message carries; None for one that is not a CompressedImage."""
    try:
        payload = json.loads(message)
        return base64.b64decode(payload["data"], validate=True)
    except (ValueError, KeyError, TypeError, binascii.Error):
        return None


class CameraTrack:
    """One camera of a recording. `times`: its frames' session times (s), sorted."""

    def __init__(self, label: str, topic: str, channel: int, start_ns: int, source: _Source) -> None:
        self.label, self.topic, self.channel = label, topic, channel
        self.start_ns = start_ns
        self._source = source
        self._ns: np.ndarray | None = None  # frame log times, ns from the start, sorted

    @property
    def frame_ns(self) -> np.ndarray:
        if self._ns is None:
            self._ns = self._source.frame_ns(self.channel, self.start_ns)
        return self._ns

    @property
    def times(self) -> np.ndarray:
        return self.frame_ns / 1e9

    def frame_at(self, t: float) -> tuple[float, bytes] | None:
        """(its session time, the JPEG) of the last frame at or before t; None before the first
        frame, or if that frame cannot be read."""
        ns = self.frame_ns
        i = int(np.searchsorted(ns, int(round(t * 1e9)), side="right")) - 1
        if i < 0:
            return None
        message = self._source.reader().message(self.channel, self.start_ns + int(ns[i]))
        jpeg = None if message is None else jpeg_of(message)
        return None if jpeg is None else (float(ns[i]) / 1e9, jpeg)

    def image_at(self, t: float) -> np.ndarray | None:
        """The frame at t as an RGB uint8 array (H x W x 3); None as frame_at, or undecodable."""
        frame = self.frame_at(t)
        if frame is None:
            return None
        import cv2  # only when a picture is wanted: it is a slow import

        bgr = cv2.imdecode(np.frombuffer(frame[1], np.uint8), cv2.IMREAD_COLOR)
        return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)

    def close(self) -> None:
        self._source.close()


class _Source:
    """Where a recording's camera frames are found: its chunk table (the summary's, or one a
    scan made) and the frame times (the replay index's, the message indexes', or the scan's)."""

    def __init__(self, path: Path, summary: FileSummary | None, channels: set[int],
                 frames: dict[int, np.ndarray] | None) -> None:
        self.path = path
        self.summary = summary
        self.channels = channels
        self.frames = frames  # channel -> frame log times, ns from the start (the index's)
        self._absolute: dict[int, np.ndarray] | None = None  # the scan's: ns since the epoch
        self._reader: ChunkReader | None = None
        self._lock = threading.Lock()

    def reader(self) -> ChunkReader:
        with self._lock:
            if self._reader is None:
                chunks = self.summary.chunks if self.summary is not None else self._scan()
                self._reader = ChunkReader(self.path, chunks, self.channels)
            return self._reader

    def frame_ns(self, channel: int, start_ns: int) -> np.ndarray:
        if self.frames is not None:
            return np.sort(self.frames.get(channel, np.empty(0, np.int64)))
        if self.summary is None:
            self.reader()
            return np.sort(self._absolute.get(channel, np.empty(0, np.int64)) - start_ns)
        return np.sort(self._indexed(channel) - start_ns)

    def _indexed(self, channel: int) -> np.ndarray:
        """The channel's log times from its MessageIndex record after each chunk holding it."""
        indexes = self.summary.chunks.message_indexes.get(channel)
        if indexes is None:
            return np.empty(0, np.int64)
        parts = []
        with self.path.open("rb") as fh:
            for offset in indexes[1]:
                fh.seek(int(offset))
                head = fh.read(INDEX_HEAD.size)
                opcode, _, got, size = INDEX_HEAD.unpack(head)
                if opcode != Opcode.MESSAGE_INDEX or got != channel:
                    continue
                pairs = np.frombuffer(fh.read(size), dtype="<u8")
                parts.append(pairs[0::2].astype(np.int64))
        return np.concatenate(parts) if parts else np.empty(0, np.int64)

    def _scan(self) -> ChunkTable:
        """A file with no summary: every chunk read once, its span and camera messages noted."""
        rows, times, by_channel = [], {c: [] for c in self.channels}, {c: [] for c in self.channels}
        with self.path.open("rb") as fh:
            records = StreamReader(fh, emit_chunks=True).records
            while True:
                offset = fh.tell()
                try:
                    record = next(records)
                except StopIteration:
                    break
                except CUT:  # a cut or damaged end: what came before stands
                    break
                if not isinstance(record, Chunk):
                    continue
                row = len(rows)
                rows.append((record.message_start_time, record.message_end_time, offset, fh.tell() - offset))
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except CUT:  # a damaged chunk: its frames are not shown
                    continue
                self._note(inner, row, times, by_channel)
        cols = np.array(rows, np.int64).reshape(-1, 4)
        self._absolute = {c: np.array(v, np.int64) for c, v in times.items()}
        return ChunkTable(cols[:, 0], cols[:, 1], cols[:, 2], cols[:, 3],
                          {c: (np.array(sorted(set(v)), np.int64), np.zeros(0, np.int64)) for c, v in by_channel.items()})

    def _note(self, inner, row: int, times: dict, by_channel: dict) -> None:
        for r in inner:
            if isinstance(r, Message) and r.channel_id in times:
                times[r.channel_id].append(r.log_time)
                by_channel[r.channel_id].append(row)

    def close(self) -> None:
        with self._lock:
            if self._reader is not None:
                self._reader.close()


def camera_tracks(path: Path, summary: FileSummary | None, start_ns: int,
                  frames: dict[str, np.ndarray] | None = None,
                  channels: dict[int, Channel] | None = None) -> dict[str, CameraTrack]:
    """The recording's cameras by label. `frames` (from the replay index): topic -> frame log
    times, ns from the start. A file without a summary names its `channels` (the ones the
    timeline's scan met)."""
    channels = summary.channels if summary is not None else (channels or {})
    schemas = summary.schema_names if summary is not None else {}
    cams: dict[str, tuple[str, int]] = {}
    for cid in sorted(channels):
        ch = channels[cid]
        label = camera_label(ch.topic)
        if label is None and schemas.get(ch.schema_id) == CAMERA_SCHEMA:
            label = ch.topic.strip("/").replace("/", "_")
        if label is not None and label not in cams:
            cams[label] = (ch.topic, cid)
    if not cams:
        return {}
    by_channel = None if frames is None else {cid: frames.get(topic, np.empty(0, np.int64))
                                              for topic, cid in cams.values()}
    source = _Source(path, summary, {cid for _, cid in cams.values()}, by_channel)
    return {label: CameraTrack(label, topic, cid, start_ns, source) for label, (topic, cid) in cams.items()}
