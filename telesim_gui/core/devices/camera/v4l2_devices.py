"""The cameras Linux knows, from /sys/class/video4linux: each /dev/videoN with the name its
driver reports ("HD Pro Webcam C920"). Read afresh each time, because a camera plugged in again
may come back under another number — that is why `camera:name=…` exists.

A USB camera usually has two nodes with the same name: the pictures (its `index` 0) and its
metadata (index 1), which opens but gives no picture; a name is matched to the first kind.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

SYSFS = Path("/sys/class/video4linux")


@dataclass(frozen=True)
class VideoDevice:
    number: int  # N of /dev/videoN: the OpenCV index
    name: str
    index: int  # which of its device's nodes: 0 gives the pictures

    @property
    def node(self) -> str:
        return f"/dev/video{self.number}"


def video_devices(root: Path | None = None) -> list[VideoDevice]:
    """The video nodes, by number; empty where there is no such folder (not Linux, none)."""
    root = SYSFS if root is None else root
    found = []
    try:
        entries = list(root.iterdir())
    except OSError:
        return []
    for entry in entries:
        match = re.fullmatch(r"video(\d+)", entry.name)
        if match is None:
            continue
        found.append(VideoDevice(int(match.group(1)), _read(entry / "name") or entry.name,
                                 int(_read(entry / "index") or 0)))
    return sorted(found, key=lambda d: d.number)


def find_by_name(part: str, devices: list[VideoDevice]) -> list[VideoDevice]:
    """The picture nodes whose name contains `part` (ignoring case), the best first."""
    wanted = part.casefold()
    matches = [d for d in devices if wanted in d.name.casefold()]
    # The picture node of each camera before any metadata node; then by number.
    return sorted(matches, key=lambda d: (d.index != 0, d.number))


def describe(devices: list[VideoDevice]) -> str:
    """For messages: "0 'Integrated Camera', 2 'HD Pro Webcam C920'", or that there is none."""
    shown = [f"{d.number} '{d.name}'" for d in devices if d.index == 0]
    return ", ".join(shown) if shown else "none"


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace").strip()
    except (OSError, ValueError):
        return ""
