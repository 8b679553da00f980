"""What the window shows instead of the twin when a profile does not load: the same lines as the CLI."""

from __future__ import annotations

from PySide6.QtGui import QFont
from PySide6.QtWidgets import QLabel, QPlainTextEdit, QVBoxLayout, QWidget


class ProblemsView(QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.title = QLabel()
        self.title.setWordWrap(True)
        self.title.setStyleSheet("font-size: 15px; font-weight: bold; color: #b00020;")
        self.lines = QPlainTextEdit()
        self.lines.setObjectName("problem-lines")
        self.lines.setReadOnly(True)
        self.lines.setFont(QFont("monospace"))
        hint = QLabel("Fix the file and choose the profile again, or pick another robot above. "
                      "`telesim-gui robot check NAME|FILE` prints the same lines.")
        hint.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.addWidget(self.title)
        layout.addWidget(self.lines, 1)
        layout.addWidget(hint)

    def show_problems(self, ref: str, problems: list[str]) -> None:
        count = len(problems)
        self.title.setText(f"The robot profile '{ref}' cannot be loaded: {count} problem{'s' if count != 1 else ''}")
        self.lines.setPlainText("\n".join(problems))
