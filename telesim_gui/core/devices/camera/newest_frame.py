"""The one-slot mailbox between a camera's capture thread and whoever shows or records its
picture: only the newest frame is kept, never a queue, so a slow reader sees a late picture
never an old one, and memory stays one frame whatever the rates.

A frame that is replaced before any reader took it is counted as dropped: that is how a reader
slower than the camera (a window drawing at 20 Hz a 30 fps camera) shows up in the status,
without the capture ever waiting for it.

Not locked itself: the camera calls it under its own lock, which also guards the connection
the frame belongs to (a frame of a closed connection is never handed out)."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.devices.camera.frame import CameraFrame


class NewestFrame:
    def __init__(self) -> None:
        self._frame: CameraFrame | None = None
        self._taken = True
        self.captured = 0
        self.dropped = 0

    def reset(self) -> None:
        """A new connection: no frame, counts from zero."""
        self._frame, self._taken = None, True
        self.captured = self.dropped = 0

    def put(self, image: np.ndarray, t: float) -> CameraFrame:
        if self._frame is not None and not self._taken:
            self.dropped += 1
        self.captured += 1
        image.flags.writeable = False  # shared by every reader from now on
        self._frame = CameraFrame(image, t, self.captured, self.dropped)
        self._taken = False
        return self._frame

    def take(self) -> CameraFrame | None:
        frame = self._frame
        if frame is not None:
            self._taken = True
        return frame

    def forget(self) -> None:
        """No newest frame (closed, or the camera is lost); not a drop, and counts are kept."""
        self._frame, self._taken = None, True

    @property
    def newest(self) -> CameraFrame | None:
        """The newest frame without taking it (for the status: its size)."""
        return self._frame
