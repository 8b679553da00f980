"""The study events above the replay's slider: one tick per event, coloured by kind.

Hovering a tick names the event (tooltip); clicking it seeks there, and a click between ticks
seeks to the time under it, as the slider below does. The ticks share the slider's
horizontal scale: `margin` is half the slider's handle, where its groove starts and ends.
"""

from __future__ import annotations

from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QColor, QPainter, QPen
from PySide6.QtWidgets import QToolTip, QWidget

from telesim_gui.core.recording.timeline import Marker

COLOURS = {"pick": "#1f77b4", "place": "#2ca02c", "drop": "#ff7f0e", "collapse": "#d62728",
           "tower": "#9467bd", "reset": "#7f7f7f", "note": "#bcbd22"}
PHASE_COLOUR = "#404040"  # phase_start, phase_end: the frame of the trial, not its content
HIT_PX = 4  # how far from a tick a click or hover still means that tick


def colour_of(kind: str) -> QColor:
    return QColor(COLOURS.get(kind, PHASE_COLOUR))


class EventMarkers(QWidget):
    seek_requested = Signal(float)  # the session time of the clicked marker

    def __init__(self, markers: list[Marker], start: float, end: float, parent=None) -> None:
        super().__init__(parent)
        self.setObjectName("event-markers")
        self.markers = list(markers)
        self.start, self.end = start, end
        self.margin = 0
        self.setFixedHeight(16)
        self.setMouseTracking(True)
        self.setToolTip("")  # tooltips are per tick, see mouseMoveEvent

    def x_of(self, t: float) -> float:
        span = max(self.end - self.start, 1e-9)
        usable = max(self.width() - 2 * self.margin, 1)
        return self.margin + (min(max(t, self.start), self.end) - self.start) / span * usable

    def t_of(self, x: float) -> float:
        """The session time under x (x_of's inverse, clamped to the recording)."""
        usable = max(self.width() - 2 * self.margin, 1)
        return self.start + min(max((x - self.margin) / usable, 0.0), 1.0) * (self.end - self.start)

    def marker_at(self, x: float) -> Marker | None:
        """The nearest marker within HIT_PX of x, or None."""
        best = min(self.markers, key=lambda m: abs(self.x_of(m.t) - x), default=None)
        return best if best is not None and abs(self.x_of(best.t) - x) <= HIT_PX else None

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        for m in self.markers:
            pen = QPen(colour_of(m.kind))
            pen.setWidth(3)
            painter.setPen(pen)
            x = self.x_of(m.t)
            painter.drawLine(QPointF(x, 2), QPointF(x, self.height() - 2))
        painter.end()

    def mouseMoveEvent(self, event) -> None:
        m = self.marker_at(event.position().x())
        if m is None:
            QToolTip.hideText()
        else:
            QToolTip.showText(event.globalPosition().toPoint(), f"{m.t - self.start:.1f} s: {m.label}", self)

    def mousePressEvent(self, event) -> None:
        """A tick seeks to its event; anywhere else on the strip to the time under the click."""
        if event.button() != Qt.MouseButton.LeftButton:
            super().mousePressEvent(event)
            return
        x = event.position().x()
        m = self.marker_at(x)
        self.seek_requested.emit(m.t if m is not None else self.t_of(x))
        event.accept()
