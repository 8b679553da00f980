"""Small pieces every panel uses: a number box that commits whole values, quiet setters that
show the model's value without echoing it back to the model as an edit, the red line that says
why something was refused, and the timer a panel reads its model on."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, QSize, Qt, QTimer
from PySide6.QtGui import QPainter
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QLabel,
    QSizePolicy,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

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


class ElidedLabel(QLabel):
    """One line that ends in "…" when it has less room than its text, with the whole text in its
    tooltip; text() is always the whole text. Its width never holds the window wider: the
    renderer's description in the status bar set the window's minimum width past a laptop's."""

    def __init__(self, text: str = "", parent: QWidget | None = None):
        super().__init__(text, parent)
        self.setToolTip(text)

    def setText(self, text: str) -> None:
        super().setText(text)
        self.setToolTip(text)

    def minimumSizeHint(self) -> QSize:
        hint = super().minimumSizeHint()
        hint.setWidth(min(hint.width(), self.fontMetrics().horizontalAdvance("x" * 12)))
        return hint

    def shown_text(self) -> str:
        """What is painted: the text, elided to the room there is."""
        return self.fontMetrics().elidedText(self.text(), Qt.TextElideMode.ElideRight, self.contentsRect().width())

    def paintEvent(self, _event) -> None:
        painter = QPainter(self)
        painter.setPen(self.palette().color(self.foregroundRole()))
        painter.drawText(self.contentsRect(), int(self.alignment()), self.shown_text())
        painter.end()


class CellNumberBox(NumberBox):
    """A NumberBox for a table cell: no step arrows (the keys still step) and as wide as a short
    value, not as its ±10 000 range: six of them share a plane's row in a dock."""

    SAMPLE = "-0.0000"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.setButtonSymbols(QDoubleSpinBox.ButtonSymbols.NoButtons)
        self.setMinimumWidth(0)

    def sizeHint(self) -> QSize:
        hint = super().sizeHint()
        hint.setWidth(self.fontMetrics().horizontalAdvance(self.SAMPLE) + 14)
        return hint

    def minimumSizeHint(self) -> QSize:
        return self.sizeHint()


def shrinkable(combo: QComboBox, chars: int = 12) -> QComboBox:
    """A list box that may be narrower than its longest entry: Qt then elides the shown entry,
    and the tooltip says it whole. Without this the longest driver's name set the dock's width,
    and a narrower dock cut the box's arrow off (a list that looked like a text field)."""
    combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
    combo.setMinimumContentsLength(chars)
    explained = combo.toolTip()  # a parameter's own help stays; the entry goes first

    def tell(_index: int = 0) -> None:
        text = combo.currentText()
        combo.setToolTip(f"{text}\n{explained}" if text and explained else text or explained)

    combo.currentIndexChanged.connect(tell)
    tell()
    return combo


class FittedStack(QStackedWidget):
    """A stack as tall as the page it shows, not its tallest page: the virtual controller's
    one line must not sit above the empty height of the script source's form."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.currentChanged.connect(self._fit)

    def _fit(self, _index: int = 0) -> None:
        # The stack's layout takes every page's minimum size, except a page whose policy is
        # Ignored: the hidden pages are, the shown one is not.
        for i in range(self.count()):
            page = self.widget(i)
            policy = (QSizePolicy.Policy.Preferred if page is self.currentWidget() else QSizePolicy.Policy.Ignored)
            page.setSizePolicy(policy, policy)
        self.updateGeometry()

    def addWidget(self, page: QWidget) -> int:
        index = super().addWidget(page)
        self._fit()
        return index

    def sizeHint(self) -> QSize:
        page = self.currentWidget()
        return page.sizeHint() if page is not None else super().sizeHint()

    def minimumSizeHint(self) -> QSize:
        page = self.currentWidget()
        return page.minimumSizeHint() if page is not None else super().minimumSizeHint()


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


# A field with a problem, as the limits dialog and the Safety dock both mark it (a dynamic
# property the style sheet picks out), so a refused value reads the same in both.
MARKED_STYLE = """
*[problem="true"] { border: 2px solid #b00020; background: #fde7ea; }
"""


def mark_problem(widget, why: str) -> None:
    """Marked with `why` as its tooltip, or unmarked when `why` is empty."""
    if bool(widget.property("problem")) == bool(why) and widget.toolTip() == why:
        return
    widget.setProperty("problem", bool(why))
    widget.setToolTip(why)
    widget.style().unpolish(widget)  # a dynamic property restyles only when polished again
    widget.style().polish(widget)
