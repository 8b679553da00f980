"""After a crash: the study's journal holds sessions that were never closed. The experimenter
picks each one up (resume: the phase comes back paused, every event kept) or closes it for good
(its events stay in the journal and in every export). Nothing is ever deleted either way.

Not modal and never exec()'d: the window opens it after it is shown, and a test clicks it.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QDialog,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.journal import SessionRecord
from telesim_gui.ui.study.labels import problem_label

Choice = Callable[[str], "str | None"]  # session_id → a problem to show, or None when done


def describe(record: SessionRecord) -> str:
    started = record.started.replace("T", " ")[:16]
    order = record.condition_order
    condition = order[record.cursor_condition] if record.cursor_condition < len(order) else "?"
    return (f"{record.participant_id} — started {started} — stopped at {condition}, "
            f"{record.cursor_phase} ({record.cursor_step})")


class RecoveryDialog(QDialog):
    def __init__(self, records: list[SessionRecord], on_resume: Choice, on_close: Choice, folder: str = "",
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("recovery-dialog")
        self.setWindowTitle("Interrupted study sessions")
        self.setModal(False)
        self.on_resume, self.on_close = on_resume, on_close
        intro = QLabel(f"The app stopped during these sessions{f' (study in {folder})' if folder else ''}. "
                       "Resume one to carry on where it stopped (the phase comes back paused), or close it: "
                       "every event logged so far is kept either way.")
        intro.setWordWrap(True)
        self.sessions = QListWidget()
        for record in records:
            item = QListWidgetItem(describe(record))
            item.setData(Qt.ItemDataRole.UserRole, record.session_id)
            self.sessions.addItem(item)
        self.sessions.setCurrentRow(0)
        self.error = problem_label("recovery-error")
        self.resume_button = QPushButton("Resume")
        self.close_button = QPushButton("Close it")
        later = QPushButton("Decide later")
        self.resume_button.clicked.connect(self.resume_selected)
        self.close_button.clicked.connect(self.close_selected)
        later.clicked.connect(self.reject)
        row = QHBoxLayout()
        for button in (self.resume_button, self.close_button, later):
            row.addWidget(button)
        column = QVBoxLayout(self)
        column.addWidget(intro)
        column.addWidget(self.sessions, 1)
        column.addWidget(self.error)
        column.addLayout(row)
        self.resize(620, 300)

    def selected(self) -> str | None:
        item = self.sessions.currentItem()
        return item.data(Qt.ItemDataRole.UserRole) if item is not None else None

    def resume_selected(self) -> None:
        """One session runs at a time: resuming one ends the dialog (the others wait for later)."""
        session_id = self.selected()
        if session_id is not None and not self._failed(self.on_resume(session_id)):
            self.accept()

    def close_selected(self) -> None:
        session_id = self.selected()
        if session_id is None or self._failed(self.on_close(session_id)):
            return
        self.sessions.takeItem(self.sessions.currentRow())
        if self.sessions.count() == 0:
            self.accept()

    def _failed(self, problem: str | None) -> bool:
        self.error.setText(problem or "")
        self.error.setVisible(bool(problem))
        return bool(problem)
