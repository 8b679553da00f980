"""Reading a session recording back as typed values, including one a crash cut short.

A file the recorder finished ends in a summary. One whose process was killed ends in the
provisional Footer of its last checkpoint (durable.py), with no summary; one cut inside a write
(or by another program's crash) ends somewhere inside a chunk. All are read front to back with
the mcap stream reader, and at the first record that cannot be read whole the reading stops
quietly (`Recording.complete` tells whether the recorder closed the file): everything up to the
last complete chunk comes back. Only a file that is not MCAP at all is refused.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import InvalidMagic, McapError
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader

from telesim_gui.core.recording.channels import CHANNELS


def _codec_errors() -> tuple[type[Exception], ...]:
    """What the chunk decompressors raise for damaged data: their own types, not McapError."""
    errors: list[type[Exception]] = [RuntimeError]  # lz4.frame's
    try:
        import zstandard

        errors.append(zstandard.ZstdError)
    except ImportError:
        pass
    return tuple(errors)


# A record cut short, or a chunk whose bytes are damaged: everything before it was whole.
CUT = (McapError, EOFError, ValueError, struct.error, *_codec_errors())


class RecordingUnreadable(ValueError):
    """The file is not a session recording (or cannot be opened); the message is for people."""


def whole_records(fh, path: Path | None = None) -> Iterator:
    """Every record of an MCAP stream in order, ending quietly at the first one cut short or
    damaged (a kill's last chunk): everything before it was whole. With `path`, a file that is no
    MCAP at all raises RecordingUnreadable naming it; without, it reads as empty."""
    records = StreamReader(fh, validate_crcs=True).records
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except InvalidMagic as exc:
            if path is None:
                return
            raise RecordingUnreadable(f"{path}: not an MCAP recording") from exc
        except CUT:
            return
        yield record


@dataclass(frozen=True)
class Recorded:
    topic: str
    t: float  # session time, s (log time minus the recording's start)
    sequence: int  # per channel, in the order record() was called: a gap is a dropped value
    value: Any  # the channel's typed value (see channels.py)


class Recording:
    """Iterate a recording's messages in file order; `topics` picks channels (default: all)."""

    def __init__(self, path: Path | str, topics: set[str] | None = None) -> None:
        self.path = Path(path)
        self.topics = topics
        self.metadata: dict[str, str] = {}
        self.complete = False  # True once a Footer with a summary was read: the recorder closed the file
        self.start_ns: int | None = None
        self.channels: dict[int, Channel] = {}  # every channel met so far, ours or not (cameras)
        try:
            with self.path.open("rb") as fh:
                magic = fh.read(8)
        except OSError as exc:
            raise RecordingUnreadable(f"{path}: cannot be read ({exc.strerror})") from exc
        if not magic.startswith(b"\x89MCAP"):
            raise RecordingUnreadable(f"{path}: not an MCAP recording")

    def __iter__(self) -> Iterator[Recorded]:
        channels = self.channels
        with self.path.open("rb") as fh:
            for record in whole_records(fh, self.path):
                if isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata) and record.name == "recording":
                    self.metadata = dict(record.metadata)
                    self.start_ns = int(self.metadata.get("start_ns", 0))
                elif isinstance(record, Message):
                    yielded = self._decode(channels.get(record.channel_id), record)
                    if yielded is not None:
                        yield yielded
                elif isinstance(record, Footer):
                    # A checkpoint's provisional Footer points to no summary: the process died.
                    self.complete = record.summary_start != 0

    def _decode(self, channel: Channel | None, message: Message) -> Recorded | None:
        if channel is None or channel.topic not in CHANNELS:
            return None  # a channel a later version added: not ours to read
        if self.topics is not None and channel.topic not in self.topics:
            return None
        t = (message.log_time - (self.start_ns or 0)) / 1e9
        payload: dict[str, Any] = json.loads(message.data)
        return Recorded(channel.topic, t, message.sequence, CHANNELS[channel.topic].decode(payload, t))


def read_recording(path: Path | str, topics: set[str] | None = None) -> Iterator[Recorded]:
    """The recording's messages as typed values, in file order (write order per channel)."""
    return iter(Recording(path, topics))
