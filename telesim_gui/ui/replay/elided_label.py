"""Long paths in a status bar: cut in the middle, so both the folder it starts in and the file's
name stay readable (Qt's status bar cuts at the right, losing the name), and whole in the
tooltip."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QSizePolicy, QWidget


def elided(text: str, widget: QWidget, width: int) -> str:
    """`text` cut in the middle to fit `width` pixels in `widget`'s font."""
    return widget.fontMetrics().elidedText(text, Qt.TextElideMode.ElideMiddle, max(width, 0))


class ElidedLabel(QLabel):
    """One line, cut in the middle to the label's width; `full_text` and the tooltip whole."""

    def __init__(self, text: str = "", parent=None) -> None:
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.setMinimumWidth(40)
        self.full_text = ""
        self.set_full_text(text)

    def set_full_text(self, text: str, tooltip: str | None = None) -> None:
        self.full_text = text
        self.setToolTip(tooltip if tooltip is not None else text)
        self._fit()

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._fit()

    def _fit(self) -> None:
        self.setText(elided(self.full_text, self, self.width()))
