"""What a camera spec names and asks, checked before anything is opened (docs/cameras.md):

    camera:0                      a local camera by index (V4L2's /dev/video0 on Linux)
    camera:/dev/video2            … or by its device node
    camera:name=C920              … or by (part of) its name, as Linux reports it
    camera:rtsp://HOST/PATH       a network stream: rtsp://, rtsps://, http:// or https:// (MJPEG)
    camera:file=PATH              a video file, looped at its own frame rate: the simulated camera

A URL is taken whole, its own ?query included (many MJPEG cameras take the user and a size
there), so the camera options below are not read from it: a stream's size and rate are the
camera's, set where its manual says. The options width, height, fps and exposure are asked of a
local camera, which may give something else (the status says so).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal
from urllib.parse import urlsplit, urlunsplit

SourceKind = Literal["index", "device", "name", "stream", "file"]
STREAM_SCHEMES = ("rtsp", "rtsps", "http", "https")
URL = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*://")
FORMS = ("an index (camera:0), a device (camera:/dev/video0), name=PART OF ITS NAME, "
         "file=PATH (a video file) or a stream URL (rtsp://…, http://…)")
OPTIONS = ("width", "height", "fps", "exposure")  # asked of a local camera only
MAX_SIDE = 16384  # pixels; more is a typo, not a camera
MAX_FPS = 1000.0


@dataclass(frozen=True)
class CameraSource:
    kind: SourceKind
    value: int | str  # the index, the device node, the part of the name, the URL, the path
    text: str  # the spec's ARG as given

    @property
    def label(self) -> str:
        """How messages name it: the spec, a stream's password left out."""
        return f"camera:{redact(self.text) if self.kind == 'stream' else self.text}"

    @property
    def local(self) -> bool:
        """A camera on this computer, which takes the options (size, rate, exposure)."""
        return self.kind in ("index", "device", "name")


def is_url(text: str) -> bool:
    return bool(URL.match(text.strip()))


def parse_source(text: str) -> CameraSource:
    """The camera `text` (the spec's ARG) names; ValueError saying what is wrong with it."""
    text = (text or "").strip()
    if not text:
        raise ValueError(f"camera: say which camera: {FORMS}")
    if is_url(text):
        return _stream(text)
    head, eq, rest = text.partition("=")
    if eq and head.lower() == "name":
        if not rest.strip():
            raise ValueError(f"camera:{text}: the name is empty; give (part of) the camera's name, "
                             "e.g. camera:name=C920")
        return CameraSource("name", rest.strip(), text)
    if eq and head.lower() == "file":
        if not rest.strip():
            raise ValueError(f"camera:{text}: the file's path is empty; e.g. camera:file=videos/task.avi")
        return CameraSource("file", str(Path(rest.strip()).expanduser()), text)
    if text.isdigit():
        return CameraSource("index", int(text), text)
    if re.fullmatch(r"-\d+", text):
        raise ValueError(f"camera:{text}: a camera's index counts from 0")
    if text.startswith("/dev/"):
        return CameraSource("device", text, text)
    raise ValueError(f"camera:{text}: not a camera spec; give {FORMS}")


def _stream(url: str) -> CameraSource:
    label = f"camera:{redact(url)}"
    try:
        parts = urlsplit(url)
        parts.port  # noqa: B018 - reading it checks it
    except ValueError as exc:
        raise ValueError(f"{label}: not a URL ({exc}; a port is a number 0..65535)") from None
    if parts.scheme.lower() not in STREAM_SCHEMES:
        raise ValueError(f"{label}: {parts.scheme}:// is not a stream this driver opens "
                         f"({', '.join(s + '://' for s in STREAM_SCHEMES)})")
    if not parts.hostname:
        raise ValueError(f"{label}: the URL has no host, e.g. camera:{parts.scheme}://192.0.2.10/stream")
    return CameraSource("stream", url, url)


def check_options(source: CameraSource, values: dict[str, Any]) -> None:
    """ValueError naming the option if one is out of range or does not apply to `source`."""
    for key in OPTIONS:
        value = values.get(key)
        if value is None:
            continue
        if not source.local:
            what = ("a video file (it plays at its own size and frame rate)" if source.kind == "file"
                    else "a network stream (its size and rate are the camera's: set them where its manual says, often in the URL)")
            raise ValueError(f"{source.label}: {key} does not apply to {what}")
        if key in ("width", "height") and not 0 < value <= MAX_SIDE:
            raise ValueError(f"{source.label}: {key} {value} is not a size in pixels (1…{MAX_SIDE})")
        if key == "fps" and not (math.isfinite(value) and 0 < value <= MAX_FPS):
            raise ValueError(f"{source.label}: fps {value} is not a frame rate (above 0, at most {MAX_FPS:g})")


def redact(url: str) -> str:
    """`url` with its password, if any, as ***: messages and logs must not show it."""
    try:
        parts = urlsplit(url)
    except ValueError:
        return url
    if parts.password is None:
        return url
    user = parts.username or ""
    host = parts.netloc.rpartition("@")[2]
    return urlunsplit(parts._replace(netloc=f"{user}:***@{host}"))
