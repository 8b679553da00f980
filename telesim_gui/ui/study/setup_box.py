"""Which study is open and who takes part: the study folder and protocol, the participant dialog,
interrupted sessions, exports and the analysis window. Bad input (an invalid protocol, a file
that is not a journal) is listed here, one line per problem, and nothing else changes."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.journal import JournalUnreadable, StudyDiskFault
from telesim_gui.core.study.protocol_loader import ProtocolInvalid, list_protocols
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import SessionStateError
from telesim_gui.ui.confirm import confirm
from telesim_gui.ui.study.analysis_window import AnalysisWindow
from telesim_gui.ui.study.labels import problem_label
from telesim_gui.ui.study.participant_dialog import ParticipantDialog
from telesim_gui.ui.study.phase_view import position_text
from telesim_gui.ui.study.recovery_dialog import RecoveryDialog
from telesim_gui.ui.study.study_export import (
    ANALYSIS_DIR,
    EXPORTS_DIR,
    export_all,
    export_start,
    export_whole_study,
    nearest_existing,
)
from telesim_gui.ui.study.study_mode import StudyMode, default_folder

END_CONFIRM = "confirm-end-session"
READ_ONLY_NOTE = ("{folder} cannot be written (read-only): the study is open to export and analyse; "
                  "to run sessions, make it writable or choose another study folder")


class StudySetup(QWidget):
    message = Signal(str)  # one line for the status bar

    def __init__(self, mode: StudyMode, parent: QWidget | None = None):
        super().__init__(parent)
        self.mode = mode
        self.participant_dialog: ParticipantDialog | None = None
        self.recovery_dialog: RecoveryDialog | None = None
        self.analysis_window: AnalysisWindow | None = None
        self.protocol_box = QComboBox()
        self.protocol_box.setEditable(True)  # a name, or the path of a protocol file
        self.protocol_box.addItems([entry.name for entry in list_protocols()])
        self.protocol_box.setCurrentText(mode.protocol_ref)
        self.protocol_box.currentTextChanged.connect(self._show_default_folder)
        self.folder_edit = QLineEdit(str(mode.chosen_folder or ""))
        browse = QPushButton("…")
        browse.setToolTip("Choose the study folder (its journal.sqlite holds everything)")
        browse.clicked.connect(self._browse)
        self.open_button = QPushButton("Open")
        self.open_button.clicked.connect(self.open_study)
        self.problems = problem_label("study-problems")
        self.new_button = QPushButton("New participant…")
        self.new_button.clicked.connect(self.new_participant)
        self.end_button = QPushButton("End session")
        self.end_button.setToolTip("End this participant's session for good (what was logged is kept)")
        self.end_button.clicked.connect(self.end_session)
        self.export_button = QPushButton("Export…")
        self.export_button.clicked.connect(lambda: self.export())
        self.analysis_button = QPushButton("Analysis…")
        self.analysis_button.clicked.connect(self.open_analysis)
        grid = QGridLayout()
        grid.addWidget(QLabel("Protocol"), 0, 0)
        grid.addWidget(self.protocol_box, 0, 1, 1, 2)
        grid.addWidget(QLabel("Folder"), 1, 0)
        grid.addWidget(self.folder_edit, 1, 1)
        grid.addWidget(browse, 1, 2)
        grid.addWidget(self.open_button, 0, 3, 2, 1)
        buttons = QHBoxLayout()
        for button in (self.new_button, self.end_button, self.export_button, self.analysis_button):
            buttons.addWidget(button)
        column = QVBoxLayout(self)
        column.setContentsMargins(0, 0, 0, 0)
        column.addLayout(grid)
        column.addWidget(self.problems)
        column.addLayout(buttons)
        self._show_default_folder(mode.protocol_ref)
        mode.session_changed.connect(lambda _s: self.refresh())
        self.refresh()

    # --- the study ------------------------------------------------------------------------------
    def chosen(self) -> tuple[str, Path | None]:
        folder = self.folder_edit.text().strip()
        return self.protocol_box.currentText().strip(), Path(folder).expanduser() if folder else None

    def _show_default_folder(self, ref: str) -> None:
        self.folder_edit.setPlaceholderText(f"{default_folder(Path(ref).stem)} (default)")

    def _browse(self) -> None:
        # Not created here (nothing is, until a participant begins): the dialog opens where it can.
        folder = QFileDialog.getExistingDirectory(self, "Study folder", str(nearest_existing(self.mode.folder)))
        if folder:
            self.folder_edit.setText(folder)

    def open_study(self) -> bool:
        ref, folder = self.chosen()
        try:
            self.mode.open(ref, folder)
        except ProtocolInvalid as exc:
            return self.show_problems([f"The protocol cannot be used ({len(exc.problems)} problems):",
                                       *map(str, exc.problems)])
        except (JournalUnreadable, OSError) as exc:
            return self.show_problems([f"The study folder cannot be used: {exc}"])
        except SessionStateError as exc:
            self.message.emit(str(exc))
            return False
        self.show_problems([READ_ONLY_NOTE.format(folder=self.mode.folder)] if self.mode.read_only else [])
        self.message.emit(f"Study open: {self.mode.protocol.name} in {self.mode.folder}"  # type: ignore[union-attr]
                          + (" (read-only)" if self.mode.read_only else ""))
        self.refresh()
        self.offer_recovery()
        return True

    def show_problems(self, lines: list[str]) -> bool:
        self.problems.setText("\n".join(lines))
        self.problems.setVisible(bool(lines))
        return not lines

    def refresh(self) -> None:
        busy = self.mode.busy
        for widget in (self.protocol_box, self.folder_edit, self.open_button, self.new_button):
            widget.setEnabled(not busy)
        self.end_button.setEnabled(busy)

    # --- who takes part -----------------------------------------------------------------------------
    def new_participant(self) -> ParticipantDialog | None:
        m = self.mode
        if m.busy:
            self.message.emit("End the session under way before adding a participant")
            return None
        opened = (m.protocol_ref, m.chosen_folder)
        if (m.journal is None or m.protocol is None or opened != self.chosen()) and not self.open_study():
            return None
        if m.read_only:
            self.message.emit(READ_ONLY_NOTE.format(folder=m.folder))
            return None
        self.participant_dialog = ParticipantDialog(m.protocol, self._begin, m.next_number(), self)  # type: ignore[arg-type]
        self.participant_dialog.show()
        return self.participant_dialog

    def _begin(self, participant: Participant) -> str | None:
        try:
            session = self.mode.begin(participant)
        except StudyDiskFault as fault:  # said in the participant dialog, and in the fault dialog
            self.mode.report_fault(fault, "the participant's session was not started")
            return str(fault)
        except (ValueError, SessionStateError) as exc:
            return str(exc)
        self.message.emit(f"Session {session.session_id} started")
        return None

    def end_session(self) -> QMessageBox | None:
        """End session: asked first, since a session ended is ended for good (the conditions
        left are never run, and it cannot be resumed). The question is not modal (confirm.py)."""
        s = self.mode.session
        if not self.mode.busy or s is None:
            return None
        text = (f"End {s.participant.participant_id}'s session now, part-way through "
                f"{position_text(s)}?\n\nWhat was logged is kept, but the session ends for good: "
                "the conditions left are not run and it cannot be resumed.")
        return confirm(self, "End the session early", text, self.end_session_now, name=END_CONFIRM)

    def end_session_now(self) -> None:
        s = self.mode.session
        if not self.mode.busy or s is None:
            return  # it ended (or finished) while the question was open
        where = position_text(s)
        try:
            self.mode.end()
        except StudyDiskFault as fault:
            self.message.emit(f"The session was not ended: {fault}")
            self.mode.report_fault(fault, "the session was not ended")
            return
        self.message.emit(f"Session {s.session_id} ended early, in {where}; everything logged is in the journal")

    def offer_recovery(self) -> RecoveryDialog | None:
        """Offer the study's interrupted sessions, if any (none is the one on screen)."""
        try:
            records = self.mode.interrupted_sessions()
        except (JournalUnreadable, OSError) as exc:
            self.show_problems([f"The study's journal cannot be read: {exc}"])
            return None
        current = self.mode.session.session_id if self.mode.session else None
        records = [r for r in records if r.session_id != current]
        if not records:
            return None
        self.recovery_dialog = RecoveryDialog(records, self._resume, self._close_interrupted,
                                              str(self.mode.folder), self)
        self.recovery_dialog.show()
        return self.recovery_dialog

    def _resume(self, session_id: str) -> str | None:
        if self.mode.busy:
            return "End the session under way before resuming another one."
        return self._recover(self.mode.resume, session_id,
                             f"Session {session_id} resumed, paused: press Resume when the participant is ready")

    def _close_interrupted(self, session_id: str) -> str | None:
        return self._recover(self.mode.close_interrupted, session_id, f"Session {session_id} closed; its events are kept")

    def _recover(self, action, session_id: str, done: str) -> str | None:
        """The recovery dialog's answer: None when `action` worked (and `done` is said), else why not."""
        try:
            action(session_id)
        except (ValueError, KeyError) as exc:
            return str(exc)
        self.message.emit(done)
        return None

    # --- results --------------------------------------------------------------------------------------
    def export(self, out_dir: Path | None = None) -> list[Path]:
        """The whole study and the session on screen as CSV; asks where when out_dir is None."""
        m = self.mode
        if m.journal is None and not self.open_study():
            return []
        if out_dir is None:
            start = export_start(m.folder / EXPORTS_DIR)
            chosen = QFileDialog.getExistingDirectory(self, "Export the study to", str(start))
            if not chosen:
                return []
            out_dir = Path(chosen)
        try:
            written = export_all(m.journal, out_dir, m.session.session_id if m.session else None)  # type: ignore[arg-type]
        except StudyDiskFault as fault:
            self._export_failed(fault)
            return []
        self.message.emit(f"Exported {len(written)} files to {out_dir}")
        return written

    def open_analysis(self) -> AnalysisWindow | None:
        """The study exported afresh to <folder>/exports, then analysed into <folder>/analysis."""
        m = self.mode
        if m.journal is None and not self.open_study():
            return None
        inputs = m.folder / EXPORTS_DIR
        try:
            export_whole_study(m.journal, inputs)  # type: ignore[arg-type]
        except StudyDiskFault as fault:
            self._export_failed(fault)
            return None
        self.analysis_window = AnalysisWindow(inputs, m.folder / ANALYSIS_DIR, self)
        self.analysis_window.show()
        self.analysis_window.run()
        return self.analysis_window

    def _export_failed(self, fault: StudyDiskFault) -> None:
        self.message.emit(f"Export failed: {fault}")
        self.mode.report_fault(fault, "the export was not written")
