"""The Study dock: run a participant's session and log what they do.

The panel owns no study state: it shows the StudySession (repainting when the session says it
changed, and its clocks at 10 Hz) and calls its methods. Its tick also ends a phase whose time
is up; the session then moves on by itself, and the questionnaire opens when it is due.
A refused action (logging with no phase running, …) becomes one status-bar line, never an error;
a disk that fails under the journal (full, read-only, removed) a dialog (disk_fault_dialog.py).
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import (
    QApplication,
    QCheckBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.journal import StudyDiskFault
from telesim_gui.core.study.session import SessionStateError, Step, StudySession
from telesim_gui.ui.panels.bridge import GuiBridge
from telesim_gui.ui.panels.widgets import show_checked
from telesim_gui.ui.study.counters_view import CountersView
from telesim_gui.ui.study.disk_fault_dialog import DiskFaultDialog
from telesim_gui.ui.study.event_keys import EVENT_KEYS, NOTE_KEY, RESET_KEY, UNDO_KEY, key_action
from telesim_gui.ui.study.labels import problem_label
from telesim_gui.ui.study.phase_view import PhaseView, elapsed_text
from telesim_gui.ui.study.questionnaire_dialog import QuestionnaireDialog
from telesim_gui.ui.study.setup_box import StudySetup
from telesim_gui.ui.study.study_mode import StudyMode

TICK_MS = 100  # 10 Hz: the countdown's seconds turn on time, and a phase ends within 0.1 s of zero
NEXT_TEXT = {Step.READY: "Skip phase", Step.QUESTIONNAIRE: "Questionnaire…", Step.DONE: "Next participant…"}


class StudyPanel(QWidget):
    message = Signal(str)  # one line for the status bar
    autopilot_toggled = Signal(bool)  # the demo: the scripted operator builds towers

    def __init__(self, mode: StudyMode, reset_twin: Callable[[], None] | None = None,
                 twin_detects: Callable[[], bool] = lambda: False, parent: QWidget | None = None):
        """`reset_twin` puts the twin's cubes back; `twin_detects` says whether the twin's
        detections count (a simulated robot), so the panel compares them with the log."""
        super().__init__(parent)
        self.setObjectName("study-panel")
        self.mode, self.reset_twin, self.twin_detects = mode, reset_twin, twin_detects
        self.session: StudySession | None = None
        self.questionnaire_dialog: QuestionnaireDialog | None = None
        self.disk_fault_dialog: DiskFaultDialog | None = None
        self._bridge: GuiBridge | None = None
        self._asked: tuple[str, int] | None = None
        self._focus_before_note: QWidget | None = None
        self.setup = StudySetup(mode)
        self.setup.message.connect(self.message)
        self.phase_view = PhaseView()
        self.condition_problems = problem_label("condition-problems")
        self.start_button, self.pause_button = QPushButton("Start"), QPushButton("Pause")
        self.stop_button, self.next_button = QPushButton("Stop"), QPushButton("Next")
        self.stop_button.setToolTip("End the running phase now, before its time is up")
        for button, slot in ((self.start_button, self.start), (self.pause_button, self.pause),
                             (self.stop_button, self.stop), (self.next_button, self.next)):
            button.clicked.connect(slot)
        self.event_actions = {k.kind: key_action(self, k.label, k.key, lambda kind=k.kind: self.log(kind))
                              for k in EVENT_KEYS}
        self.note_action = key_action(self, "Note…", NOTE_KEY, self.begin_note, "Write a note into the log")
        self.undo_action = key_action(self, "Undo", UNDO_KEY, self.undo, "Take back your last event")
        self.reset_button = QPushButton(f"Reset cubes ({RESET_KEY})")
        self.reset_button.setToolTip("Log a reset and put the cubes back on the triangle")
        self.reset_button.clicked.connect(self.reset_cubes)
        self.note_edit = QLineEdit()
        self.note_edit.setPlaceholderText("Note for the log; Enter records it")
        self.note_edit.returnPressed.connect(self.log_note)
        self.note_edit.hide()
        self.last_event = QLabel()
        self.counters = CountersView()
        self.record_phases_box = QCheckBox("Record each phase (MCAP, in the session's folder)")
        self.record_phases_box.setObjectName("record-phases")
        self.record_phases_box.setChecked(True)
        self.autopilot_button = QPushButton("Autopilot (demo)")
        self.autopilot_button.setCheckable(True)
        self.autopilot_button.setToolTip("A scripted operator drives the twin and builds towers")
        self.autopilot_button.toggled.connect(self.autopilot_toggled)
        self._layout()
        self.timer = QTimer(self)
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self.tick)
        self.timer.start()
        mode.session_changed.connect(self.set_session)
        mode.disk_fault.connect(self.show_disk_fault)
        self.set_session(mode.session)

    def _layout(self) -> None:
        controls = QHBoxLayout()
        for button in (self.start_button, self.pause_button, self.stop_button, self.next_button):
            controls.addWidget(button)
        keys = QGridLayout()
        for i, action in enumerate((*self.event_actions.values(), self.note_action, self.undo_action)):
            button = QToolButton()
            button.setDefaultAction(action)
            button.setMinimumHeight(32)
            button.setSizePolicy(self.reset_button.sizePolicy())
            keys.addWidget(button, i // 4, i % 4)
        keys.addWidget(self.reset_button, 1, 3)
        column = QVBoxLayout(self)
        for widget in (self.setup, self.phase_view, self.condition_problems):
            column.addWidget(widget)
        column.addLayout(controls)
        column.addLayout(keys)
        for widget in (self.note_edit, self.last_event, self.counters, self.record_phases_box, self.autopilot_button):
            column.addWidget(widget)
        column.addStretch(1)

    def shortcut_actions(self) -> list:
        """The one-key log, for the window to hold too (so the keys work with the dock floating)."""
        return [*self.event_actions.values(), self.note_action, self.undo_action]

    # --- what the panel shows -----------------------------------------------------------------
    def set_session(self, session: StudySession | None) -> None:
        if self._bridge is not None:
            self._bridge.deleteLater()
        self.session = session
        self._bridge = GuiBridge(session.changed, lambda _s: self.refresh(), self) if session else None
        self.refresh()

    def refresh(self) -> None:
        s = self.session
        self.setup.refresh()  # End session and the study's fields follow the session's step
        self.phase_view.show_session(s)
        self.phase_view.show_clocks(s)
        self.counters.show_counts(s, self.twin_detects())
        step = s.step if s else None
        self.start_button.setText("Resume" if step == Step.PAUSED else
                                  f"Start {s.phase}" if s and step != Step.DONE else "Start")
        self.start_button.setEnabled(step in (Step.READY, Step.PAUSED))
        self.pause_button.setEnabled(step == Step.RUNNING)
        self.stop_button.setEnabled(step in (Step.RUNNING, Step.PAUSED))
        self.next_button.setText(NEXT_TEXT.get(step, "Next"))  # type: ignore[arg-type]
        self.next_button.setEnabled(step in NEXT_TEXT)
        if s is not None and step == Step.QUESTIONNAIRE and self._asked != (s.session_id, s.condition_index):
            self._asked = (s.session_id, s.condition_index)
            self.ask_questionnaire()

    def tick(self) -> None:
        s = self.session
        if s is None:
            return
        step = s.step
        try:
            s.tick()  # ends the phase at zero
        except StudyDiskFault as fault:
            self.disk_failed(fault, "the phase's end was not logged (it is tried again)" if s.remaining_s <= 0
                             else "the phase's time so far was not saved")
            return
        if s.step != step:
            self.refresh()  # the next step (and its questionnaire) shows with the zero
        else:
            self.phase_view.show_clocks(s)

    # --- the experimenter's controls --------------------------------------------------------------
    def _do(self, action: Callable[[], object], not_done: str = "that was not done") -> object:
        if self.session is None:
            self.message.emit("No session: open a study and add a participant (New participant…)")
            return None
        try:
            done = action()
        except SessionStateError as exc:
            self.message.emit(str(exc))
            return None
        except StudyDiskFault as fault:
            self.disk_failed(fault, not_done)
            return None
        self.refresh()  # at once, not when the queued `changed` arrives: the next click must fit
        return done

    def start(self) -> None:
        s = self.session
        self._do(lambda: s.resume() if s.step == Step.PAUSED else s.start(),  # type: ignore[union-attr]
                 "the phase did not start")

    def pause(self) -> None:
        self._do(lambda: self.session.pause(), "the phase was not paused")  # type: ignore[union-attr]

    def stop(self) -> None:
        self._do(lambda: self.session.stop(), "the phase was not stopped")  # type: ignore[union-attr]

    def next(self) -> None:
        step = self.session.step if self.session else Step.DONE
        if step == Step.READY:
            self._do(lambda: self.session.skip(), "the phase was not skipped")  # type: ignore[union-attr]
        elif step == Step.QUESTIONNAIRE:
            self.ask_questionnaire()
        elif step == Step.DONE:
            self.setup.new_participant()

    def log(self, kind: str, note: str = ""):
        event = self._do(lambda: self.session.log(kind, note=note),  # type: ignore[union-attr]
                         f"the {kind} was not logged")
        if event is not None:
            self.last_event.setText(f"Logged {kind} at {elapsed_text(event.t_s)}")
        return event

    def reset_cubes(self) -> None:
        """Cubes back on the triangle: logged as a reset while a phase runs, and always done."""
        if self.session is not None and self.session.phase_running:
            self.log("reset")
        if self.reset_twin is not None:
            self.reset_twin()

    def begin_note(self) -> None:
        if self.session is None or not self.session.phase_running:
            self.message.emit("No phase is running: a note goes into a phase's log")
            return
        self._focus_before_note = QApplication.focusWidget()
        self.note_edit.show()
        self.note_edit.setFocus()

    def log_note(self) -> None:
        text = self.note_edit.text().strip()
        if text:
            self.log("note", note=text)
        self.note_edit.clear()
        self.note_edit.hide()
        if self._focus_before_note is not None:  # back to the twin view, where the keys work
            self._focus_before_note.setFocus()

    def undo(self) -> None:
        undone = self._do(lambda: self.session.undo(), "nothing was undone")  # type: ignore[union-attr]
        if self.session is not None and self.session.journal.fault is None:
            self.last_event.setText(f"Undone: {undone.event} at {elapsed_text(undone.t_s)}" if undone
                                    else "Nothing of yours to undo in this phase")

    def ask_questionnaire(self) -> QuestionnaireDialog | None:
        s = self.session
        if s is None or s.step != Step.QUESTIONNAIRE:
            return None
        if self.questionnaire_dialog is not None:
            self.questionnaire_dialog.close()
        condition = s.condition.name if s.condition else ""
        self.questionnaire_dialog = QuestionnaireDialog(s.questionnaires, f"After {condition} — "
                                                        f"{s.participant.participant_id}", self._answer, self)
        self.questionnaire_dialog.show()
        return self.questionnaire_dialog

    def _answer(self, answers) -> str | None:
        try:
            self.session.submit_questionnaire(answers)  # type: ignore[union-attr]
        except StudyDiskFault as fault:
            self.disk_failed(fault, "the answers were not recorded (they are still in the form)")
            return str(fault)
        except (ValueError, SessionStateError) as exc:
            return str(exc)
        self.message.emit("Answers recorded")
        return None

    # --- the disk failing --------------------------------------------------------------------------
    def disk_failed(self, fault: StudyDiskFault, not_done: str) -> None:
        """Every refused write is a status line; the first of a spell also a dialog (show_disk_fault)."""
        self.message.emit(f"{not_done[:1].upper()}{not_done[1:]}: {fault}")
        self.mode.report_fault(fault, not_done)

    def show_disk_fault(self, fault: StudyDiskFault, not_done: str = "") -> DiskFaultDialog:
        if self.disk_fault_dialog is None:
            self.disk_fault_dialog = DiskFaultDialog(self)
        self.disk_fault_dialog.say(str(fault), not_done)
        return self.disk_fault_dialog

    def show_condition_problems(self, lines: list[str]) -> None:
        """What the window could not set up for the condition (see condition_setup.py)."""
        self.condition_problems.setText("\n".join(lines))
        self.condition_problems.setVisible(bool(lines))

    def show_autopilot(self, on: bool) -> None:
        show_checked(self.autopilot_button, on)
