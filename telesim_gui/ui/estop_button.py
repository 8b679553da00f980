"""The E-stop button: big, red, always visible; shows LATCHED until reset.

Its size never changes: a button that grew when it latched pushed the toolbar's last actions
("Open recording") into the overflow menu, and a control that jumps under the hand is one an
operator misses. It is sized once for the wider of its two faces.
"""

from __future__ import annotations

from PySide6.QtWidgets import QPushButton

STYLE_ARMED = ("QPushButton { background: #c62828; color: white; font-weight: bold; font-size: 16px;"
               " border: 3px solid #7f0000; border-radius: 8px; padding: 10px 22px; }"
               " QPushButton:pressed { background: #8e0000; }")
STYLE_LATCHED = ("QPushButton { background: #ffeb3b; color: #7f0000; font-weight: bold; font-size: 16px;"
                 " border: 3px solid #7f0000; border-radius: 8px; padding: 10px 22px; }")


class EStopButton(QPushButton):
    def __init__(self, parent=None):
        super().__init__("E-STOP", parent)
        self.setObjectName("estop-button")
        self._fix_size()
        self.setToolTip("Stop every output at once; latches until reset (Ctrl+R). Keys: Esc anywhere in "
                        "the window, its questions and dialogs included; Space anywhere except while "
                        "typing in a text field (there it types a space)")
        self.show_latched(False)

    def _fix_size(self) -> None:
        hints = []
        for latched in (False, True):
            self.show_latched(latched)
            self.ensurePolished()  # the style sheet's padding and font count in the hint
            hints.append(self.sizeHint())
        self.setFixedSize(max(h.width() for h in hints), max(48, *(h.height() for h in hints)))

    def show_latched(self, latched: bool) -> None:
        self.setText("E-STOP LATCHED" if latched else "E-STOP")
        self.setStyleSheet(STYLE_LATCHED if latched else STYLE_ARMED)
