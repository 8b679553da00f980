"""A camera's channel in a session recording: `/camera/<label>/compressed`, one JPEG a message.

The schema is Foxglove's well-known `foxglove.CompressedImage` (schemas.COMPRESSED_IMAGE), so
Foxglove's Image panel shows it as it is. Message encoding json, as every channel of the
recording: {"timestamp": {"sec", "nsec"} (= the log time), "frame_id": the label, "data": the
JPEG in base64 (JSON has no bytes), "format": "jpeg"}, plus "seq" (the camera's frame number on
its connection: a gap is a frame the feed missed), "width" and "height" (pixels), which a reader
that does not know them ignores. The log time is the session time of the capture: the frame's
capture time (time.monotonic() of the process that captured it; CLOCK_MONOTONIC is system-wide)
minus the monotonic time of the session's t = 0.

Unlike the channels of channels.py, a camera channel is registered when its camera first sends
a frame (MCAP allows a channel to appear mid-file), with the camera's metadata on the channel:
spec, width, height, fps (the recording's rate cap) and quality (JPEG, 1..100).
"""

from __future__ import annotations

import base64
import binascii
import json
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.records import Channel as McapChannel
from mcap.records import Message, Metadata

from telesim_gui.core.recording import schemas
from telesim_gui.core.recording.channels import Channel, _stamp
from telesim_gui.core.recording.reader import RecordingUnreadable, whole_records

PREFIX, SUFFIX = "/camera/", "/compressed"
LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,31}")
LABEL_RULE = "1 to 32 letters, digits, '-' or '_', starting with a letter or digit"


@dataclass(frozen=True, eq=False)
class CameraImage:
    """One recorded picture: the compressed bytes as the camera's feed encoded them."""

    frame_id: str  # the camera's label
    data: bytes
    format: str = "jpeg"
    seq: int = 0
    width: int = 0
    height: int = 0


def label_problem(label: str) -> str | None:
    """Why `label` cannot name a camera's channel, or None."""
    if LABEL.fullmatch(label or ""):
        return None
    return f"{label!r} is not a camera label ({LABEL_RULE})"


def camera_topic(label: str) -> str:
    """The topic of the camera `label`; ValueError for a label that cannot be one."""
    problem = label_problem(label)
    if problem:
        raise ValueError(problem)
    return f"{PREFIX}{label}{SUFFIX}"


def is_camera_topic(topic: str) -> bool:
    return topic.startswith(PREFIX) and topic.endswith(SUFFIX) and \
        LABEL.fullmatch(topic[len(PREFIX):-len(SUFFIX)]) is not None


def label_of(topic: str) -> str:
    return topic[len(PREFIX):-len(SUFFIX)]


def encode(image: CameraImage, log_ns: int) -> dict[str, Any]:
    return {"timestamp": _stamp(log_ns), "frame_id": image.frame_id,
            "data": base64.b64encode(image.data).decode("ascii"), "format": image.format,
            "seq": image.seq, "width": image.width, "height": image.height}


def decode(message: dict[str, Any], _t: float = 0.0) -> CameraImage:
    """ValueError if the message is not a compressed image."""
    try:
        data = base64.b64decode(message["data"], validate=True)
        return CameraImage(str(message["frame_id"]), data, str(message["format"]), int(message.get("seq", 0)),
                           int(message.get("width", 0)), int(message.get("height", 0)))
    except (KeyError, TypeError, binascii.Error) as exc:
        raise ValueError(f"not a compressed image ({type(exc).__name__}: {exc})") from None


def camera_channel(topic: str) -> Channel:
    """The channel description of a camera topic, as channels.CHANNELS gives the fixed ones."""
    return Channel(topic, schemas.COMPRESSED_IMAGE, encode, decode)


def channel_metadata(spec: str, width: int, height: int, fps: float, quality: int) -> dict[str, str]:
    """The camera's metadata on its MCAP channel (MCAP metadata values are strings)."""
    return {"spec": spec, "width": str(int(width)), "height": str(int(height)), "fps": f"{float(fps):g}",
            "quality": str(int(quality))}


def read_camera_frames(path: Path | str, topic: str | None = None) -> Iterator[tuple[str, float, CameraImage]]:
    """(topic, session time s, CameraImage) of every camera frame in the recording, in file
    order; `topic` picks one camera. A file a crash cut short is read up to its last whole chunk."""
    path = Path(path)
    channels: dict[int, McapChannel] = {}
    start_ns = 0
    try:
        fh = path.open("rb")
    except OSError as exc:
        raise RecordingUnreadable(f"{path}: cannot be read ({exc.strerror})") from exc
    with fh:
        for record in whole_records(fh):
            if isinstance(record, McapChannel):
                channels[record.id] = record
            elif isinstance(record, Metadata) and record.name == "recording":
                start_ns = int(record.metadata.get("start_ns", 0))
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None or not is_camera_topic(channel.topic) or topic not in (None, channel.topic):
                    continue
                t = (record.log_time - start_ns) / 1e9
                yield channel.topic, t, decode(json.loads(record.data), t)


def camera_channels(path: Path | str) -> dict[str, dict[str, str]]:
    """Each camera topic of the recording with its channel metadata (spec, size, fps, quality)."""
    found: dict[str, dict[str, str]] = {}
    with Path(path).open("rb") as fh:
        for record in whole_records(fh):
            if isinstance(record, McapChannel) and is_camera_topic(record.topic):
                found.setdefault(record.topic, dict(record.metadata))
    return found
