"""The twin view: paints the renderer process's latest frame on a timer.

The renderer writes frames into shared memory as fast as it draws them; this widget looks at
the newest one ~60 times a second and repaints only when it changed, so a fast renderer never
floods the event loop with one signal per frame.
"""

from __future__ import annotations

import time
from collections import deque

from PySide6.QtCore import QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QImage, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget

POLL_MS = 16


class TwinView(QWidget):
    frame_painted = Signal(int)  # sequence number of the frame just painted

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumSize(320, 240)
        self._renderer = None
        self._image: QImage | None = None
        self._pixels = None  # the numpy buffer behind _image: QImage does not own it
        self._seq = -1
        self._paint_times: deque[float] = deque(maxlen=120)
        self.painted_frames = 0
        self.message = "starting the renderer…"
        self._timer = QTimer(self)
        self._timer.setInterval(POLL_MS)
        self._timer.timeout.connect(self._poll)

    def attach(self, renderer) -> None:
        self._renderer = renderer
        self._timer.start()

    def detach(self) -> None:
        self._timer.stop()
        self._renderer = None

    def set_message(self, text: str) -> None:
        self.message = text
        self.update()

    @property
    def fps(self) -> float:
        times = [t for t in self._paint_times if t > time.monotonic() - 1.0]
        return float(len(times))

    @property
    def has_frame(self) -> bool:
        return self._image is not None

    def _poll(self) -> None:
        if self._renderer is None:
            return
        latest = self._renderer.latest_frame()
        if latest is None:
            return
        seq, rgb = latest
        if seq == self._seq:
            return
        self._seq = seq
        self._pixels = rgb
        h, w, _ = rgb.shape
        self._image = QImage(rgb.data, w, h, 3 * w, QImage.Format.Format_RGB888)
        self.update()

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(32, 34, 38))
        if self._image is not None:
            iw, ih = self._image.width(), self._image.height()
            scale = min(self.width() / iw, self.height() / ih)
            w, h = iw * scale, ih * scale
            target = QRectF((self.width() - w) / 2, (self.height() - h) / 2, w, h)
            painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
            painter.drawImage(target, self._image)
            self.painted_frames += 1
            self._paint_times.append(time.monotonic())
            self.frame_painted.emit(self._seq)
        else:
            painter.setPen(QColor(220, 220, 220))
            painter.drawText(self.rect(), Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, self.message)
        painter.end()
