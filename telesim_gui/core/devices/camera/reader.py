"""What a camera driver opens: a reader its capture thread pulls pictures from. The base class
(camera.py) does the rest — the thread, the newest-frame slot, the counts, the reconnecting —
so a driver for another library (PyAV, a vendor SDK) only writes its reader. Events worth
counting (a file played again from its start) go to the `count` the driver's _open() is given."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class CameraLost(Exception):
    """The device stopped giving pictures (unplugged, the stream ended, the file vanished); the
    message says why, for people. The camera shows "error" and reopens it until it is back."""


class FrameReader(Protocol):
    # Seconds between pictures when the reader must be paced (a video file, played at its own
    # frame rate); None when read() itself waits for the device's next picture.
    period: float | None
    # Things worth saying while it works (the device gave another size than asked); may be empty.
    notes: tuple[str, ...]

    def read(self) -> np.ndarray:
        """The next picture, height x width x 3 uint8 RGB; CameraLost when there is none."""
        ...

    def release(self) -> None:
        """Let the device go; called once, on the capture thread (or by connect() on failure)."""
        ...
