"""Small pieces every panel uses: a number box that commits whole values, quiet setters that
show the model's value without echoing it back to the model as an edit, the red line that says
why something was refused, and the timer a panel reads its model on."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, Qt, QTimer
from PySide6.QtWidgets import QDoubleSpinBox, QLabel, QVBoxLayout, QWidget

# Wide on purpose: an out-of-range value must reach the profile schema and get its message there,
# not be clamped silently by the widget.
WIDE = 1e4


class NumberBox(QDoubleSpinBox):
    """Shows 2.15 as '2.15', and commits on Enter, focus-out or a step: never per keystroke,
    because each commit is a new profile applied to the running pipeline.

    The wheel never changes it: scrolling a panel past a live limit must not edit the limit (the
    event goes on to the table or scroll area around it), and the wheel does not give it focus."""

    def __init__(self, lo: float = -WIDE, hi: float = WIDE, decimals: int = 4, step: float = 0.01,
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.setRange(lo, hi)
        self.setDecimals(decimals)
        self.setSingleStep(step)
        self.setKeyboardTracking(False)
        self.setMinimumWidth(80)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

    def wheelEvent(self, event) -> None:
        event.ignore()

    def textFromValue(self, value: float) -> str:
        text = f"{value:.{self.decimals()}f}".rstrip("0")
        return text + "0" if text.endswith(".") else text


def show_value(box: QDoubleSpinBox, value: float) -> None:
    if box.value() != value:
        box.blockSignals(True)
        box.setValue(value)
        box.blockSignals(False)


def show_checked(box, on: bool) -> None:
    if box.isChecked() != on:
        box.blockSignals(True)
        box.setChecked(on)
        box.blockSignals(False)


def show_text(edit, text: str) -> None:
    if edit.text() != text and not edit.hasFocus():  # never overwrite what the user is typing
        edit.blockSignals(True)
        edit.setText(text)
        edit.blockSignals(False)


def stack_top_down(panel: QWidget, *widgets: QWidget) -> QVBoxLayout:
    """`widgets` one under the other at the top of `panel`; the room left over stays below them
    (a tall dock does not spread its groups apart)."""
    layout = QVBoxLayout(panel)
    for widget in widgets:
        layout.addWidget(widget)
    layout.addStretch(1)
    return layout


def refusal_label(name: str) -> QLabel:
    """The red line at a panel's foot saying why its last edit or request was refused
    (selectable, so the experimenter can copy it into a report)."""
    label = QLabel()
    label.setObjectName(name)
    label.setWordWrap(True)
    label.setStyleSheet("color: #b00020;")
    label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    return label


def start_polling(owner: QObject, ms: int, poll: Callable[[], None]) -> QTimer:
    """`poll` now and then every `ms` on the GUI thread, for as long as `owner` lives: panels
    read their model on a timer, so a model changed on another thread never touches a widget.
    The panel's stop() stops the timer before the docks delete it (the model may be gone)."""
    timer = QTimer(owner)
    timer.setInterval(ms)
    timer.timeout.connect(poll)
    timer.start()
    poll()
    return timer
