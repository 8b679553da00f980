"""One camera in the camera dock: a line saying which camera and how it runs, and its picture.

The picture is the camera's newest frame, painted at the widget's size keeping its aspect. A
frame is turned into B, G, R, 255 only when it is painted (a newer one often replaces it first),
since Qt scales 32-bit pictures in its fast path (a 640×480 frame into a dock tile: 0.3 ms
against RGB888's 1.2); scaling happens once, as it is painted. While the camera has no picture (opening, lost) the
widget shows why in words, and never the last picture: a camera that is gone must not look live.
"""

from __future__ import annotations

import cv2
from PySide6.QtCore import QRectF, Qt, Signal
from PySide6.QtGui import QColor, QImage, QPainter
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSizePolicy, QVBoxLayout, QWidget

from telesim_gui.core.devices.camera.camera_report import CameraReport, shown_spec
from telesim_gui.core.devices.camera.frame import CameraFrame
from telesim_gui.ui.panels.widgets import ElidedLabel

BACKGROUND = QColor(32, 34, 38)
TEXT = QColor(220, 220, 220)
ERROR_TEXT = QColor(255, 214, 0)


def fitted(width: int, height: int, image_w: int, image_h: int) -> QRectF:
    """The largest rectangle of the image's aspect inside width x height, centred."""
    scale = min(width / max(1, image_w), height / max(1, image_h))
    w, h = image_w * scale, image_h * scale
    return QRectF((width - w) / 2, (height - h) / 2, w, h)


class CameraPicture(QWidget):
    """The newest frame of one camera, or why there is none."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumSize(160, 120)  # a laptop's dock column holds two, one above the other
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)  # paints every pixel itself
        self.frame: CameraFrame | None = None
        self._image: QImage | None = None
        self._pixels = None  # the buffer behind _image, which does not own it
        self.message = "opening…"
        self.error = False
        self.painted_frames = 0

    def show_frame(self, frame: CameraFrame) -> None:
        """Show `frame` at the next paint (a newer one before then replaces it: never a queue)."""
        if frame is self.frame:
            return
        self.frame = frame
        self._image = None  # made from the frame when it is painted
        self.update()

    def _frame_image(self) -> QImage | None:
        if self._image is None and self.frame is not None:
            self._pixels = cv2.cvtColor(self.frame.image, cv2.COLOR_RGB2BGRA)
            self._image = QImage(self._pixels.data, self.frame.width, self.frame.height, self._pixels.strides[0],
                                 QImage.Format.Format_RGB32)
        return self._image

    def show_message(self, text: str, error: bool = False) -> None:
        """No picture: `text` instead (and the last picture is gone)."""
        if self.frame is None and text == self.message and error == self.error:
            return
        self.frame, self._image, self._pixels = None, None, None
        self.message, self.error = text, error
        self.update()

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), BACKGROUND)
        image = self._frame_image()
        if image is not None:
            painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
            painter.drawImage(fitted(self.width(), self.height(), image.width(), image.height()), image)
            self.painted_frames += 1
        else:
            painter.setPen(ERROR_TEXT if self.error else TEXT)
            painter.drawText(self.rect().adjusted(8, 8, -8, -8),
                             Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, self.message)
        painter.end()


class SpecLabel(ElidedLabel):
    """A spec elided in its middle: a long path keeps its start (the kind) and its end (the
    file's or the stream's name)."""

    def shown_text(self) -> str:
        return self.fontMetrics().elidedText(self.text(), Qt.TextElideMode.ElideMiddle, self.contentsRect().width())


class CameraTile(QWidget):
    """A camera's line — its spec, then "29.8 fps · 3 dropped" or "lost" — Retry and Remove,
    and its picture (or why there is none, in words). The spec gives way (elided, whole in its
    tooltip); the rate and drops are always shown whole."""

    remove_asked = Signal(str)  # the spec
    retry_asked = Signal(str)

    def __init__(self, spec: str, parent=None):
        super().__init__(parent)
        self.spec = spec
        self.setObjectName("camera-tile")
        self.spec_label = SpecLabel(shown_spec(spec))  # a stream's password never on screen
        self.spec_label.setObjectName("camera-spec-label")
        self.state_label = QLabel("opening…")
        self.state_label.setObjectName("camera-state")
        self.line_text = ""
        self.retry_button = QPushButton("Retry")
        self.retry_button.setToolTip("Try again to open this camera")
        self.retry_button.setVisible(False)
        self.retry_button.clicked.connect(lambda: self.retry_asked.emit(self.spec))
        self.remove_button = QPushButton("Remove")
        self.remove_button.setToolTip("Close this camera and take it off the dock")
        self.remove_button.clicked.connect(lambda: self.remove_asked.emit(self.spec))
        for button in (self.retry_button, self.remove_button):
            button.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # a click; the keys stay with the twin view
        self.picture = CameraPicture()
        head = QHBoxLayout()
        head.setContentsMargins(0, 0, 0, 0)
        head.addWidget(self.spec_label, 1)
        head.addWidget(self.state_label)
        head.addWidget(self.retry_button)
        head.addWidget(self.remove_button)
        box = QVBoxLayout(self)
        box.setContentsMargins(0, 0, 0, 0)
        box.setSpacing(2)
        box.addLayout(head)
        box.addWidget(self.picture, 1)

    def show_report(self, report: CameraReport) -> None:
        if self.line_text != report.line:
            self.line_text = report.line  # the whole line, in the tooltips
            self.spec_label.setText(report.spec)
            self.spec_label.setToolTip(report.line)
            self.state_label.setText(report.brief)
            self.state_label.setToolTip(report.line)
            self.state_label.setStyleSheet("color: #b00020; font-weight: bold;" if report.state == "error" else "")
        self.retry_button.setVisible(report.can_retry)
        if report.state != "connected":
            self.picture.show_message(report.message or report.line.partition(" · ")[2],
                                      error=report.state == "error")
        elif self.picture.frame is None:
            self.picture.show_message("waiting for the first picture…")
