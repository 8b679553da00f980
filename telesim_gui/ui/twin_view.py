"""The twin view: paints the renderer process's latest frame on a timer, and moves its camera.

The renderer writes frames into shared memory as fast as it draws them; this widget looks at
the newest one ~60 times a second and repaints only when it changed, so a fast renderer never
floods the event loop with one signal per frame.

Mouse: left-drag orbits, right- or middle-drag pans, the wheel zooms. Ctrl+left-drag leaves
the camera alone and reports world points on a horizontal plane instead (target_drag_*), so
the main window can move a virtual controller by dragging in the picture. A click takes the
keyboard focus: the virtual controller's keys then go nowhere else.

The picture fills the widget: it is scaled to cover it, never letterboxed. The owner asks the
renderer for pictures at the widget's aspect (render_size_wanted, once a resize has settled), so
once the new size is drawn nothing is cropped; until then the old picture's edges are.

While the twin helps the operator, set_assist_overlay() writes what it does in a box at the top
right ("ASSIST · right · descending"), small enough to leave the arm in view; "" clears it.

A picture that no longer follows the robot must not look live: set_fault() greys it and writes
why across it (the renderer stopped, the pipeline's process stopped) until clear_fault().
"""

from __future__ import annotations

import math
import time
from collections import deque

import cv2
from PySide6.QtCore import QPoint, QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QFont, QImage, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget

from telesim_gui.render.camera import CameraView, orbit, pan, pixel_to_ray, ray_plane, zoom

POLL_MS = 16
ORBIT_DEG_PER_PX = 0.3  # a drag across a 640-pixel picture turns the view about 190 degrees
ZOOM_PER_NOTCH = 0.85  # one wheel notch (120 eighths of a degree) moves 15 % closer
FAULT_VEIL = QColor(40, 40, 40, 190)  # over a stale picture: still recognisable, clearly not live
FAULT_TEXT = QColor(255, 214, 0)
ASSIST_BOX = QColor(0, 77, 153, 200)  # the twin's help: a blue of its own, not a fault's yellow
ASSIST_TEXT = QColor(255, 255, 255)
RESIZE_SETTLE_MS = 200  # a window dragged larger asks for one new render size, not one per pixel


def render_size(width: int, height: int, pixels: int) -> tuple[int, int]:
    """A picture of about `pixels` pixels (the renderer's cost per frame stays put) at the
    aspect of a width x height widget, never larger than the widget; widths a multiple of 8
    (whole 32-bit scanlines for the RGB image)."""
    aspect = max(0.25, min(4.0, width / max(1, height)))
    w = min(math.sqrt(pixels * aspect), float(width))
    w8 = max(8, int(round(w / 8)) * 8)
    return w8, max(8, int(round(w8 / aspect)))


class TwinView(QWidget):
    frame_painted = Signal(int)  # sequence number of the frame just painted
    # A new frame was taken and will be painted at the next repaint: what else repaints on it
    # (the camera tiles) joins the same repaint, one flush to the screen instead of several.
    frame_taken = Signal()
    camera_changed = Signal(CameraView)  # after every orbit, pan, zoom or set_view
    # Ctrl+left-drag: the world point (numpy xyz) under the mouse on the drag plane.
    target_drag_started = Signal(object)
    target_dragged = Signal(object)
    target_drag_finished = Signal(object)  # the last point reached
    render_size_wanted = Signal(int, int)  # the widget's size settled: render at this size

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumSize(320, 240)
        # Every pixel is painted (the picture covers the widget, or the background is filled):
        # Qt need not repaint the docks and the window under it first, 30 times a second.
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)
        # Clicked, the view takes the keyboard (the virtual controller's keys), away from
        # whichever box had it before.
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self._faults: dict[str, str] = {}  # what stopped ("renderer", "pipeline") -> why, for people
        self._renderer = None
        self._which = "main"
        self._drag_height: float | None = None
        self._gesture: tuple[str, QPointF, CameraView] | None = None  # kind, press point, view then
        self._last_drag_point = None
        self._image: QImage | None = None
        self._pixels = None  # the numpy buffer behind _image (B, G, R, 255): QImage does not own it
        self._seq = -1
        self._paint_times: deque[float] = deque(maxlen=120)
        self.painted_frames = 0
        self.message = "starting the renderer…"
        self.assist_overlay = ""  # what the twin does for the operator, "" when it does nothing
        self._timer = QTimer(self)
        self._timer.setInterval(POLL_MS)
        self._timer.timeout.connect(self._poll)
        self.render_pixels = 640 * 480  # the owner's budget per picture (render_size)
        self._settle = QTimer(self)
        self._settle.setSingleShot(True)
        self._settle.setInterval(RESIZE_SETTLE_MS)
        self._settle.timeout.connect(lambda: self.render_size_wanted.emit(*self.wanted_render_size()))

    def wanted_render_size(self) -> tuple[int, int]:
        """The picture size that fills this widget exactly, within the pixel budget."""
        return render_size(self.width(), self.height(), self.render_pixels)

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._settle.start()

    def attach(self, renderer, which: str = "main") -> None:
        """Show one of the renderer's views ("main", or "second" once it is enabled)."""
        self._renderer = renderer
        self._which = which
        self._seq = -1
        self._timer.start()

    def detach(self) -> None:
        self._timer.stop()
        self._renderer = None
        self._gesture = None

    # --- camera ----------------------------------------------------------------------------
    @property
    def view(self) -> CameraView | None:
        """The renderer's camera for this view: whoever set it last (a preset, the mouse)."""
        return self._renderer.camera(self._which) if self._renderer is not None else None

    def set_view(self, view: CameraView) -> None:
        if self._renderer is not None:
            self._renderer.set_camera(view, self._which)
        self.camera_changed.emit(view)

    def set_drag_height(self, z: float | None) -> None:
        """Height (m) of the plane Ctrl+drag moves on; None: through the camera's target."""
        self._drag_height = None if z is None else float(z)

    def _image_rect(self) -> QRectF | None:
        if self._image is None:
            return None
        iw, ih = self._image.width(), self._image.height()
        scale = max(self.width() / iw, self.height() / ih)  # cover: a wrong aspect crops, never bars
        w, h = iw * scale, ih * scale
        return QRectF((self.width() - w) / 2, (self.height() - h) / 2, w, h)

    def _drag_point(self, pos: QPointF, view: CameraView):
        """The world point under pos on the horizontal drag plane, or None (off the picture,
        or the ray runs above the horizon)."""
        rect = self._image_rect()
        if rect is None or not rect.contains(pos):
            return None
        iw, ih = self._image.width(), self._image.height()
        x = (pos.x() - rect.x()) * iw / rect.width()
        y = (pos.y() - rect.y()) * ih / rect.height()
        origin, direction = pixel_to_ray(view, iw, ih, x, y)
        z = view.target[2] if self._drag_height is None else self._drag_height
        return ray_plane(origin, direction, (0.0, 0.0, z), (0.0, 0.0, 1.0))

    def mousePressEvent(self, event) -> None:
        self.setFocus(Qt.FocusReason.MouseFocusReason)
        view = self.view
        button, pos = event.button(), event.position()
        if view is None or self._gesture is not None:
            return
        if button == Qt.MouseButton.LeftButton and event.modifiers() & Qt.KeyboardModifier.ControlModifier:
            point = self._drag_point(pos, view)
            self._gesture = ("target", pos, view)
            self._last_drag_point = point
            if point is not None:
                self.target_drag_started.emit(point)
        elif button == Qt.MouseButton.LeftButton:
            self._gesture = ("orbit", pos, view)
        elif button in (Qt.MouseButton.RightButton, Qt.MouseButton.MiddleButton):
            self._gesture = ("pan", pos, view)
        event.accept()

    def mouseMoveEvent(self, event) -> None:
        if self._gesture is None:
            return
        kind, start, view = self._gesture
        pos = event.position()
        dx, dy = pos.x() - start.x(), pos.y() - start.y()
        # Each move starts again from the view at the press, so rounding never accumulates.
        if kind == "orbit":
            self.set_view(orbit(view, -dx * ORBIT_DEG_PER_PX, -dy * ORBIT_DEG_PER_PX))
        elif kind == "pan":
            rect = self._image_rect()
            self.set_view(pan(view, dx, dy, rect.height() if rect is not None else self.height()))
        else:
            point = self._drag_point(pos, view)
            if point is not None:
                if self._last_drag_point is None:
                    self.target_drag_started.emit(point)
                else:
                    self.target_dragged.emit(point)
                self._last_drag_point = point
        event.accept()

    def mouseReleaseEvent(self, event) -> None:
        if self._gesture is None:
            return
        if self._gesture[0] == "target" and self._last_drag_point is not None:
            self.target_drag_finished.emit(self._last_drag_point)
        self._gesture = None
        self._last_drag_point = None
        event.accept()

    def wheelEvent(self, event) -> None:
        view = self.view
        notches = event.angleDelta().y() / 120
        if view is None or not notches:
            return
        self.set_view(zoom(view, ZOOM_PER_NOTCH ** notches))
        event.accept()

    def set_message(self, text: str) -> None:
        self.message = text
        self.update()

    # --- faults ------------------------------------------------------------------------------
    def set_assist_overlay(self, text: str) -> None:
        if text != self.assist_overlay:
            self.assist_overlay = text
            self.update()

    def set_fault(self, key: str, text: str) -> None:
        """Grey the picture and show `text` over it until clear_fault(key)."""
        if self._faults.get(key) != text:
            self._faults[key] = text
            self.update()

    def clear_fault(self, key: str) -> None:
        if self._faults.pop(key, None) is not None:
            self.update()

    @property
    def faults(self) -> dict[str, str]:
        return dict(self._faults)

    @property
    def greyed(self) -> bool:
        return bool(self._faults)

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
        latest = self._renderer.latest_frame(max(self._seq, 0), self._which)
        if latest is None:
            return
        seq, rgb = latest
        self._seq = seq
        # Qt scales a 32-bit picture in its fast path: drawn over an 800-pixel-wide view, RGB888
        # cost 4.3 ms a frame and RGB32 1.9 (the swap to B, G, R, 255 costs 0.05 ms).
        self._pixels = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGRA)
        h, w, _ = rgb.shape
        self._image = QImage(self._pixels.data, w, h, 4 * w, QImage.Format.Format_RGB32)
        self.update()
        self.frame_taken.emit()

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        target = self._image_rect()
        if target is None:  # (a picture covers the widget: nothing to fill under it)
            painter.fillRect(self.rect(), QColor(32, 34, 38))
        if target is not None:
            painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
            painter.drawImage(target, self._image)
            if not self._faults:  # a stale picture repainted is not a frame shown
                self.painted_frames += 1
                self._paint_times.append(time.monotonic())
                self.frame_painted.emit(self._seq)
        elif not self._faults:
            painter.setPen(QColor(220, 220, 220))
            painter.drawText(self.rect(), Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, self.message)
        if self.assist_overlay and not self._faults:
            self._paint_assist(painter)
        if self._faults:
            self._paint_faults(painter)
        painter.end()

    def _paint_assist(self, painter: QPainter) -> None:
        font = QFont(painter.font())
        font.setBold(True)
        painter.setFont(font)
        box = painter.fontMetrics().boundingRect(self.assist_overlay).adjusted(-8, -4, 8, 4)
        # Top right: the arm stands in the middle, the first-run help opens at the top left.
        box.moveTopRight(QPoint(self.width() - 10, 10))
        painter.fillRect(box, ASSIST_BOX)
        painter.setPen(ASSIST_TEXT)
        painter.drawText(box, Qt.AlignmentFlag.AlignCenter, self.assist_overlay)

    def _paint_faults(self, painter: QPainter) -> None:
        painter.fillRect(self.rect(), FAULT_VEIL)
        font = QFont(painter.font())
        font.setBold(True)
        font.setPointSizeF(max(font.pointSizeF(), 10.0) * 1.3)
        painter.setFont(font)
        painter.setPen(FAULT_TEXT)
        text = "\n\n".join(self._faults.values())
        painter.drawText(self.rect().adjusted(24, 24, -24, -24),
                         Qt.AlignmentFlag.AlignCenter | Qt.TextFlag.TextWordWrap, text)
