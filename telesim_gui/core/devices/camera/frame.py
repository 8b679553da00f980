"""What a camera hands out: the newest picture with when and which it was, and a status
snapshot the window can poll a few times a second."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

CameraState = Literal["disconnected", "connected", "error"]


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One picture. `image` is height x width x 3, uint8, in RGB order (what Qt's RGB888, Pillow,
    matplotlib and an MCAP/Foxglove `rgb8` image take as they are), and read-only: one frame is
    shared by every reader (the window, the recorder), so none may paint on it.

    `t` is this process's time.monotonic() when the frame came out of the decoder; `seq` counts
    the frames this connection captured, from 1, so a gap between two frames a reader took is
    the number it missed; `dropped` is the camera's dropped count when this frame was captured
    (frames nobody took before a newer one replaced them, docs/cameras.md)."""

    image: np.ndarray
    t: float
    seq: int
    dropped: int = 0

    @property
    def width(self) -> int:
        return int(self.image.shape[1])

    @property
    def height(self) -> int:
        return int(self.image.shape[0])


@dataclass(frozen=True)
class CameraStatus:
    """A camera's health: what the window shows beside the picture."""

    state: CameraState = "disconnected"
    captured: int = 0  # frames captured since connect()
    fps: float = 0.0  # frames captured during the last second
    dropped: int = 0  # captured frames nobody took before the next one replaced them
    last_error: str | None = None  # why it is in "error", or a note while connected
    width: int | None = None  # of the newest frame
    height: int | None = None
    simulated: bool = False  # a video file played as a camera, not a device
    counts: dict[str, int] = field(default_factory=dict)  # e.g. {"reconnects": 1, "loops": 3}
