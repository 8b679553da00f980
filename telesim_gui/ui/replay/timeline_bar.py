"""The replay's transport: the study-event ticks over a slider, play/pause, speed, the time, and
"Correct event…" (the last event at or before the playhead).

It only shows and asks: the window owns the Playback clock, moves this bar with `show_time`,
and acts on `seek_requested`, `event_clicked`, `correct_requested`, `play_toggled` and
`speed_changed`. Under the slider, a line names the ticks' colours. The controls never take the
keyboard focus, so Space and the arrow keys stay the window's (play/pause, ±5 s).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QStyle,
    QStyleOptionSlider,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.recording.playback import SPEEDS
from telesim_gui.core.recording.timeline import ReplayTimeline
from telesim_gui.ui.replay.markers import EventMarkers, legend_html

MS = 1000  # the slider counts milliseconds of session time from the start


class JumpSlider(QSlider):
    """A slider a click moves to where it lands, as a playhead should (Qt's own steps a page
    towards the click); the handle, once there, drags on from the same press."""

    def mousePressEvent(self, event) -> None:
        if event.button() == Qt.MouseButton.LeftButton and not self._on_handle(event.position().toPoint()):
            self.setValue(self.value_at(event.position().x()))
        super().mousePressEvent(event)

    def value_at(self, x: float) -> int:
        """The value under x, on the groove the handle's centre runs along."""
        option = QStyleOptionSlider()
        self.initStyleOption(option)
        groove = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, option,
                                             QStyle.SubControl.SC_SliderGroove, self)
        handle = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, option,
                                             QStyle.SubControl.SC_SliderHandle, self)
        span = groove.width() - handle.width()
        pos = round(x - groove.x() - handle.width() / 2)
        return QStyle.sliderValueFromPosition(self.minimum(), self.maximum(), pos, max(span, 1), option.upsideDown)

    def _on_handle(self, point) -> bool:
        option = QStyleOptionSlider()
        self.initStyleOption(option)
        handle = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, option,
                                             QStyle.SubControl.SC_SliderHandle, self)
        return handle.contains(point)


class TimelineBar(QWidget):
    seek_requested = Signal(float)
    event_clicked = Signal(object)  # a study event's tick: its Marker
    correct_requested = Signal(object)  # a Marker to correct, or None: the last event at the playhead
    play_toggled = Signal()
    speed_changed = Signal(float)

    def __init__(self, timeline: ReplayTimeline, parent=None) -> None:
        super().__init__(parent)
        self.setObjectName("timeline-bar")
        self.start, self.end = timeline.start, timeline.end
        self.markers = EventMarkers(timeline.markers, self.start, self.end)
        self.slider = JumpSlider(Qt.Orientation.Horizontal)
        self.slider.setObjectName("replay-slider")
        self.slider.setRange(0, max(int(round((self.end - self.start) * MS)), 1))
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.slider.valueChanged.connect(self._slider_moved)
        self.play_button = QToolButton()
        self.play_button.setObjectName("play-button")
        self.play_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.play_button.setToolTip("Play / pause (Space)")
        self.play_button.clicked.connect(self.play_toggled.emit)
        self.speed_box = QComboBox()
        self.speed_box.setObjectName("speed-box")
        self.speed_box.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        for speed in SPEEDS:
            self.speed_box.addItem(f"×{speed:g}", speed)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_box.currentIndexChanged.connect(lambda i: self.speed_changed.emit(self.speed_box.itemData(i)))
        self.time_label = QLabel()
        self.time_label.setObjectName("time-label")
        self.correct_button = QToolButton()
        self.correct_button.setObjectName("correct-event-button")
        self.correct_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.correct_button.setText("Correct event…")
        self.correct_button.clicked.connect(lambda: self.correct_requested.emit(None))
        self.markers.seek_requested.connect(self.seek_requested.emit)
        self.markers.event_clicked.connect(self.event_clicked.emit)
        self.markers.correct_requested.connect(self.correct_requested.emit)
        self.legend = QLabel(legend_html(timeline.markers))
        self.legend.setObjectName("tick-legend")
        self.legend.setTextFormat(Qt.TextFormat.RichText)
        font = self.legend.font()
        font.setPointSizeF(max(font.pointSizeF() * 0.85, 7.0))
        self.legend.setFont(font)
        self.legend.setVisible(bool(timeline.markers))

        track = QVBoxLayout()
        track.setSpacing(0)
        track.addWidget(self.markers)
        track.addWidget(self.slider)
        track.addWidget(self.legend)
        row = QHBoxLayout(self)
        row.setContentsMargins(6, 2, 6, 2)
        row.addWidget(self.play_button)
        row.addLayout(track, 1)
        row.addWidget(self.speed_box)
        row.addWidget(self.time_label)
        row.addWidget(self.correct_button)
        self._align_markers()
        self.show_playing(False)
        self.show_time(self.start)

    def _align_markers(self) -> None:
        option = QStyleOptionSlider()
        self.slider.initStyleOption(option)
        handle = self.slider.style().pixelMetric(QStyle.PixelMetric.PM_SliderLength, option, self.slider)
        self.markers.margin = handle // 2

    def _slider_moved(self, value: int) -> None:
        self.seek_requested.emit(self.start + value / MS)

    def show_time(self, t: float) -> None:
        self.slider.blockSignals(True)  # the playhead moving the slider is not a seek
        self.slider.setValue(int(round((t - self.start) * MS)))
        self.slider.blockSignals(False)
        self.time_label.setText(f"{t - self.start:6.1f} / {self.end - self.start:.1f} s")

    def show_playing(self, playing: bool) -> None:
        self.play_button.setText("❚❚" if playing else "▶")

    def allow_corrections(self, allowed: bool, why: str) -> None:
        """Whether this recording's events can be corrected here; `why` is the button's tooltip."""
        self.markers.can_correct = allowed
        self.correct_button.setEnabled(allowed)
        self.correct_button.setToolTip(why)

    def show_speed(self, speed: float) -> None:
        self.speed_box.blockSignals(True)
        self.speed_box.setCurrentIndex(self.speed_box.findData(speed))
        self.speed_box.blockSignals(False)
