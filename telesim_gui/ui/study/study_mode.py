"""The study the window runs: one study folder's journal, its protocol and the participant's
session. It outlives panels and profile switches (a condition may open another robot), so the
window holds it; the Study panel shows it and the window follows its conditions.

Nothing is created on disk until a participant begins: looking for interrupted sessions reads a
journal only if one is already there.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, Signal

from telesim_gui.core import paths
from telesim_gui.core.study.journal import FILENAME, SessionRecord, StudyDiskFault, StudyJournal
from telesim_gui.core.study.journal_faults import READ_ONLY
from telesim_gui.core.study.protocol import Assistance, Protocol
from telesim_gui.core.study.protocol_loader import DEFAULT_PROTOCOL, load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import SessionStateError, Step, StudySession
from telesim_gui.ui.panels.bridge import GuiBridge

INTERRUPTED_CLOSE = "interrupted: closed by the experimenter after a restart"


def default_folder(protocol_name: str) -> Path:
    return paths.user_studies_dir() / protocol_name


class StudyMode(QObject):
    session_changed = Signal(object)  # the StudySession now shown (a new, resumed or ended one)
    condition_due = Signal(object)  # a Condition became the current one: the window sets it up
    disk_fault = Signal(object, str)  # a StudyDiskFault and what it stopped: the first of each spell
    # The Assistance the pipeline should run now: the condition's while one of its phases runs or
    # is paused (the arm is held then anyway), direct otherwise. Emitted when it changes.
    assistance_due = Signal(object)

    def __init__(self, protocol_ref: str = DEFAULT_PROTOCOL, folder: Path | None = None, *,
                 clock: Callable[[], float] = time.monotonic, parent: QObject | None = None):
        """`folder` None: the protocol's default folder, paths.user_studies_dir()/<name>."""
        super().__init__(parent)
        self.protocol_ref = protocol_ref
        self.chosen_folder = Path(folder) if folder else None
        self.clock = clock
        self.protocol: Protocol | None = None
        self.journal: StudyJournal | None = None
        self.session: StudySession | None = None
        self._bridge: GuiBridge | None = None
        self._applied: tuple[str, int] | None = None
        self._fault_said: tuple[StudyJournal | None, int] | None = None
        self.assistance = Assistance()  # what assistance_due last said

    # --- which study ----------------------------------------------------------------------------
    @property
    def folder(self) -> Path:
        if self.chosen_folder is not None:
            return self.chosen_folder
        name = self.protocol.name if self.protocol else Path(self.protocol_ref).stem
        return default_folder(name)

    @property
    def read_only(self) -> bool:
        """The study is open only to read (its folder cannot be written): export, but log nothing."""
        return self.journal is not None and self.journal.read_only

    @property
    def busy(self) -> bool:
        """A session is under way: the study may not change under it."""
        return self.session is not None and self.session.step != Step.DONE

    def open(self, protocol_ref: str | None = None, folder: Path | None = None) -> None:
        """Load the protocol and open the folder's journal (created if new). ProtocolInvalid or
        JournalUnreadable (ValueErrors with lines for people) leave the study open before as it was."""
        if self.busy:
            raise SessionStateError("end the session under way before opening another study")
        protocol = load_protocol(protocol_ref or self.protocol_ref)
        target = Path(folder) if folder else default_folder(protocol.name)
        try:
            journal = StudyJournal.open(target)
        except StudyDiskFault as fault:
            if fault.kind != READ_ONLY or not (target / FILENAME).is_file():
                raise
            journal = StudyJournal.open_to_read(target)  # read-only media: it still exports
        self.close_journal()
        self.protocol_ref, self.protocol, self.journal = protocol_ref or self.protocol_ref, protocol, journal
        self.chosen_folder = Path(folder) if folder else None

    def ensure_open(self) -> None:
        if self.journal is None or self.protocol is None:
            self.open(self.protocol_ref, self.chosen_folder)

    def next_number(self) -> int:
        taken = [p.number for p in self.journal.participants()] if self.journal else []
        return max(taken, default=0) + 1

    # --- sessions -------------------------------------------------------------------------------
    def begin(self, participant: Participant) -> StudySession:
        """A new session for `participant` (ValueError: ID or number in use, no consent)."""
        self.ensure_open()
        assert self.journal is not None and self.protocol is not None
        if self.busy:
            raise SessionStateError("end the session under way before starting another one")
        self._show(StudySession(self.journal, self.protocol, participant, clock=self.clock))
        return self.session  # type: ignore[return-value]

    def interrupted_sessions(self) -> list[SessionRecord]:
        """Sessions the app stopped during (open in the journal). JournalUnreadable if the
        journal is there but cannot be read."""
        if self.journal is None:
            if not (self.folder / FILENAME).is_file():
                return []
            self.journal = StudyJournal.open(self.folder)
        if self.journal.read_only:
            return []  # none can be resumed where nothing can be written
        return self.journal.open_sessions()

    def resume(self, session_id: str) -> StudySession:
        """Pick an interrupted session up where it stopped (every event kept, the phase paused)."""
        assert self.journal is not None
        self._show(StudySession.recover(self.journal, session_id, clock=self.clock))
        return self.session  # type: ignore[return-value]

    def close_interrupted(self, session_id: str) -> None:
        """Close an interrupted session for good; its events stay in the journal and the exports."""
        assert self.journal is not None
        self.journal.close_session(session_id, INTERRUPTED_CLOSE)

    def end(self, reason: str = "ended by the experimenter") -> None:
        if self.session is not None:
            self.session.close(reason)

    def _show(self, session: StudySession) -> None:
        if self._bridge is not None:
            self._bridge.deleteLater()
        self.session, self._applied = session, None
        self._bridge = GuiBridge(session.changed, self._session_moved, self)
        self.session_changed.emit(session)
        self._session_moved(session)

    @property
    def phase_assists(self) -> bool:
        """A phase runs or is paused: the protocol decides the assistance, not the window's box."""
        return self.session is not None and self.session.phase_running

    def _follow_assistance(self) -> None:
        s = self.session
        due = s.condition.assistance if s is not None and s.phase_running and s.condition else Assistance()
        if due != self.assistance:
            self.assistance = due
            self.assistance_due.emit(due)

    def _session_moved(self, session) -> None:
        """A condition is set up once, when the session reaches it (not on every change)."""
        if session is not self.session:
            return
        self._follow_assistance()
        if session.condition is None:
            return
        key = (session.session_id, session.condition_index)
        if key != self._applied:
            self._applied = key
            self.condition_due.emit(session.condition)

    # --- the twin's detections --------------------------------------------------------------------
    def take_auto_events(self, controller) -> int:
        """Log what the twin detected since the last call, if a phase runs on a simulated robot,
        and the twin's assist_start / assist_end in any phase (its help, robot or not; cube is the
        goal, note why it ended). Called on every poll whatever the study is doing, so events
        made between phases are dropped, never logged into the next one. Returns how many were logged."""
        marks = [(e.kind, e.cube, "") for e in controller.take_task_events()]
        if not controller.robot_output.simulated:
            marks = []  # the twin does not mirror a real arm's cubes: its detections count for nothing
        marks += [(e.kind, e.goal, e.note) for e in controller.take_assist_events()]
        s = self.session
        if not marks or s is None or s.step != Step.RUNNING:
            return 0
        logged = 0
        for kind, cube, note in marks:
            try:
                s.log(kind, cube=cube, note=note, source="auto")
            except SessionStateError:
                break  # the phase's time was up: the rest belongs to no phase
            except StudyDiskFault as fault:
                self.report_fault(fault, f"the twin's {kind} was not logged")
                break
            logged += 1
        return logged

    # --- the disk failing -----------------------------------------------------------------------
    def report_fault(self, fault: StudyDiskFault, not_done: str = "") -> bool:
        """Say a disk fault (disk_fault) once per spell: while the disk goes on refusing (every
        checkpoint of a running phase on a full disk), the experimenter is not shown it again
        until a write has gone through in between. True if it was said now."""
        spell = (self.journal, self.journal.fault_spells if self.journal is not None else -1)
        if self._fault_said is not None and self._fault_said[0] is spell[0] and spell[1] >= 0 \
                and self._fault_said[1] == spell[1]:
            return False
        self._fault_said = spell
        self.disk_fault.emit(fault, not_done)
        return True

    # --- shutdown -------------------------------------------------------------------------------
    def shut_down(self) -> None:
        """The window closes: a running phase is paused (its time checkpointed) and the session
        left open in the journal, so the next start offers to resume it."""
        if self.session is not None and self.session.step == Step.RUNNING:
            # A disk that fails now keeps the last checkpoint: the restart picks the phase up there.
            with contextlib.suppress(SessionStateError, StudyDiskFault):
                self.session.pause()
        self.close_journal()

    def close_journal(self) -> None:
        if self.journal is not None:
            self.journal.close()
            self.journal = None
