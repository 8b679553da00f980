"""The study events above the replay's slider: one tick per event, coloured by kind.

Hovering a tick names the event (tooltip); clicking it asks to see it (`event_clicked`: the
window plays from two seconds before it), and a click between ticks seeks to the time under
it, as the slider below does. A right click on a tick offers to correct it
(`correct_requested`). An event an experimenter corrected is drawn dim and struck through, and
its correction as a tick of its own (a dot on top) at the time the correction says — the
recorded one moved by the change of its time in the phase; a withdrawn event ("did not happen")
is struck with no tick beside it. The ticks share the slider's horizontal scale: `margin` is
half the slider's handle, where its groove starts and ends.

Ticks closer than TICK_GAP_PX on the strip (a pick and a tower a few ms apart, a correction
beside its event) are stacked in lanes, one over the other, instead of drawn on top of each
other; `legend_html()` names the colours (the timeline bar shows it under the slider).
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QColor, QPainter, QPen
from PySide6.QtWidgets import QMenu, QToolTip, QWidget

from telesim_gui.core.recording.timeline import Marker, event_label
from telesim_gui.core.study.records import WITHDRAWN, StudyEvent
from telesim_gui.ui.replay.correctable import why_not_correctable

COLOURS = {"pick": "#1f77b4", "place": "#2ca02c", "drop": "#ff7f0e", "collapse": "#d62728",
           "tower": "#9467bd", "reset": "#7f7f7f", "note": "#bcbd22",
           # The twin's help, in cyan: drawn (and named in the legend) as the phase's frame before,
           # so a blend study's timeline seemed full of phase boundaries.
           "assist_start": "#17becf", "assist_end": "#0e7c86"}
PHASE_COLOUR = "#404040"  # phase_start, phase_end: the frame of the trial, not its content
STRUCK_ALPHA = 70
STRIKE_COLOUR = "#202020"
HIT_PX = 4  # how far from a tick a click or hover still means that tick
TICK_GAP_PX = 6  # ticks nearer than this on the strip go in lanes one over the other
MAX_LANES = 3  # past that, a tick shares the lane whose last tick is farthest from it
STRIP_PX = 18


def colour_of(kind: str) -> QColor:
    return QColor(COLOURS.get(kind, PHASE_COLOUR))


def lanes_of(xs: list[float], gap: float = TICK_GAP_PX, max_lanes: int = MAX_LANES) -> list[int]:
    """A lane for each tick at `xs` (in ascending order): the lowest whose last tick is at least
    `gap` to the left; with every lane that close, the one whose last tick is farthest."""
    last: list[float] = []
    lanes = []
    for x in xs:
        lane = next((i for i, seen in enumerate(last) if x - seen >= gap), None)
        if lane is None:
            if len(last) < max_lanes:
                lane = len(last)
                last.append(x)
            else:
                lane = min(range(len(last)), key=lambda i: last[i])
        last[lane] = x
        lanes.append(lane)
    return lanes


def legend_html(markers: list[Marker]) -> str:
    """What the tick colours mean, for the kinds this recording has (rich text, one line)."""
    kinds = list(dict.fromkeys(m.kind for m in markers))
    if not kinds:
        return ""
    shown = [k for k in COLOURS if k in kinds]
    if any(k not in COLOURS for k in kinds):
        shown.append("phase")

    def swatch(kind: str) -> str:
        colour = COLOURS.get(kind, PHASE_COLOUR)
        return f"<span style='color:{colour}'>&#9646;</span>&nbsp;{kind.replace('_', ' ')}"

    return "&nbsp;&nbsp;".join([*map(swatch, shown), "<s>struck</s>: corrected", "&bull; on top: a correction"])


@dataclass(frozen=True)
class Tick:
    """What one tick stands for: a recorded event (`superseded_by`: the correction that has the
    last word on it, if any), or a correction drawn for the event it corrects (`correction_of`)."""

    marker: Marker
    superseded_by: StudyEvent | None = None
    correction_of: Marker | None = None

    @property
    def struck(self) -> bool:
        return self.superseded_by is not None

    def newest(self) -> Marker:
        """The event a correction of this tick must correct: the newest of its chain."""
        e = self.superseded_by
        if e is None:
            return self.marker
        return Marker(_moved(self.marker, e), e.event, event_label(e), e)


def _moved(marker: Marker, correction: StudyEvent) -> float:
    """Where a correction sits on the recording's time axis: the recorded event's time moved by
    the change of its time in the phase (both count from the same phase start)."""
    if marker.event is None:
        return marker.t
    return marker.t + (correction.t_s - marker.event.t_s)


def ticks_of(markers: list[Marker], corrections: dict[int, StudyEvent]) -> list[Tick]:
    """The ticks for the recorded markers under `corrections` (superseded event_id -> the
    correction with the last word), in time order."""
    recorded = {m.event.event_id for m in markers if m.event is not None}
    ticks, drawn = [], set()
    for m in markers:
        newer = corrections.get(m.event.event_id) if m.event is not None else None
        ticks.append(Tick(m, newer))
        if newer is None or newer.event == WITHDRAWN or newer.event_id in recorded or newer.event_id in drawn:
            continue  # a withdrawal has no tick; a correction in the recording has its own already
        drawn.add(newer.event_id)
        ticks.append(Tick(Marker(_moved(m, newer), newer.event, event_label(newer), newer), correction_of=m))
    return sorted(ticks, key=lambda k: k.marker.t)


def tick_text(tick: Tick, start: float) -> str:
    m = tick.marker
    text = f"{m.t - start:.1f} s: {m.label}"
    if tick.superseded_by is not None:
        e = tick.superseded_by
        said = ("withdrawn (did not happen)" if e.event == WITHDRAWN
                else f"corrected to {event_label(e)} at {_moved(m, e) - start:.1f} s")
        text += f" — {said}: {e.reason}" if e.reason else f" — {said}"
    elif tick.correction_of is not None:
        was = tick.correction_of
        text += f" — correction of {was.label} at {was.t - start:.1f} s"
        text += f": {m.event.reason}" if m.event is not None and m.event.reason else ""
    return text


class EventMarkers(QWidget):
    seek_requested = Signal(float)  # a click between ticks: the session time under it
    event_clicked = Signal(object)  # a click on a tick: its Marker
    correct_requested = Signal(object)  # "Correct event…" on a tick: the Marker to correct

    def __init__(self, markers: list[Marker], start: float, end: float, parent=None) -> None:
        super().__init__(parent)
        self.setObjectName("event-markers")
        self.markers = list(markers)
        self.corrections: dict[int, StudyEvent] = {}
        self.ticks = ticks_of(self.markers, self.corrections)
        self.start, self.end = start, end
        self.margin = 0
        self.can_correct = False  # the window says whether this recording's events can be corrected
        self.setFixedHeight(STRIP_PX)
        self.setMouseTracking(True)
        self.setToolTip("")  # tooltips are per tick, see mouseMoveEvent

    def set_corrections(self, corrections: dict[int, StudyEvent]) -> None:
        self.corrections = dict(corrections)
        self.ticks = ticks_of(self.markers, self.corrections)
        self.update()

    def tick_of(self, marker: Marker) -> Tick | None:
        return next((k for k in self.ticks if k.marker == marker), None)

    def x_of(self, t: float) -> float:
        span = max(self.end - self.start, 1e-9)
        usable = max(self.width() - 2 * self.margin, 1)
        return self.margin + (min(max(t, self.start), self.end) - self.start) / span * usable

    def t_of(self, x: float) -> float:
        """The session time under x (x_of's inverse, clamped to the recording)."""
        usable = max(self.width() - 2 * self.margin, 1)
        return self.start + min(max((x - self.margin) / usable, 0.0), 1.0) * (self.end - self.start)

    def placed(self) -> list[tuple[Tick, float, int]]:
        """Each tick with its x on the strip and its lane (0 at the top), at the strip's width now."""
        xs = [self.x_of(k.marker.t) for k in self.ticks]  # the ticks are in time order
        return list(zip(self.ticks, xs, lanes_of(xs), strict=True))

    def lane_count(self) -> int:
        return max((lane for _, _, lane in self.placed()), default=0) + 1

    def tick_at(self, x: float, y: float | None = None) -> Tick | None:
        """The tick within HIT_PX of x (in the lane under y, if given and one is there), nearest
        first; or None."""
        near = [(abs(tx - x), lane, tick) for tick, tx, lane in self.placed() if abs(tx - x) <= HIT_PX]
        if y is not None and near:
            lane_h = self.height() / self.lane_count()
            in_lane = [n for n in near if n[1] == min(int(y // lane_h), self.lane_count() - 1)]
            near = in_lane or near
        return min(near, key=lambda n: n[0])[2] if near else None

    def marker_at(self, x: float, y: float | None = None) -> Marker | None:
        tick = self.tick_at(x, y)
        return None if tick is None else tick.marker

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        placed = self.placed()
        lane_h = self.height() / (max((lane for _, _, lane in placed), default=0) + 1)
        for tick, x, lane in placed:
            top, bottom = lane * lane_h + 1, (lane + 1) * lane_h - 1
            colour = colour_of(tick.marker.kind)
            if tick.struck:
                colour.setAlpha(STRUCK_ALPHA)
            pen = QPen(colour)
            pen.setWidth(3)
            painter.setPen(pen)
            painter.drawLine(QPointF(x, top + 1), QPointF(x, bottom - 1))
            if tick.struck:
                painter.setPen(QPen(QColor(STRIKE_COLOUR), 1.5))
                painter.drawLine(QPointF(x - 4, bottom - 1), QPointF(x + 4, top + 1))
            elif tick.correction_of is not None:
                painter.setPen(Qt.PenStyle.NoPen)
                painter.setBrush(colour_of(tick.marker.kind))
                radius = min(3.0, lane_h / 3)
                painter.drawEllipse(QPointF(x, top + radius), radius, radius)
        painter.end()

    def mouseMoveEvent(self, event) -> None:
        tick = self.tick_at(event.position().x(), event.position().y())
        if tick is None:
            QToolTip.hideText()
        else:
            QToolTip.showText(event.globalPosition().toPoint(), tick_text(tick, self.start), self)

    def mousePressEvent(self, event) -> None:
        """A tick asks to see its event; anywhere else on the strip seeks to the time under it."""
        x = event.position().x()
        tick = self.tick_at(x, event.position().y())
        if event.button() == Qt.MouseButton.LeftButton:
            if tick is not None:
                self.event_clicked.emit(tick.marker)
            else:
                self.seek_requested.emit(self.t_of(x))
            event.accept()
        elif event.button() == Qt.MouseButton.RightButton and tick is not None:
            self._offer_correction(tick, event.globalPosition().toPoint())
            event.accept()
        else:
            super().mousePressEvent(event)

    def _offer_correction(self, tick: Tick, where) -> None:
        target = tick.newest()
        menu = QMenu(self)
        action = menu.addAction(f"Correct event {target.event.event_id}…" if target.event else "Correct event…")
        why = why_not_correctable(target.event)
        action.setEnabled(self.can_correct and why is None)
        if why is not None and target.event is not None:
            menu.addAction(why[0].upper() + why[1:]).setEnabled(False)  # said where the choice is refused
        action.triggered.connect(lambda: self.correct_requested.emit(target))
        menu.popup(where)
        self.context_menu = menu  # kept: a test (and Qt) needs it alive while it shows
