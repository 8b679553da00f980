"""The replay's link to its study's corrections: which of the recording's events were corrected,
and a correction made from the replay (the CorrectionDialog, core/study/corrections.py).

A phase's recording lives in its study's folder; the corrections are rows of that study's
journal, made after the session (from this window or `telesim-gui study correct`), so they are
read from the journal, and those a recording holds itself (a correction made while it was
recording) are added. A recording outside a study folder has nothing to correct against: the
window says so on its "Correct event…" button. The dialog is opened window-modal and not run
in a nested event loop (`open`, not `exec`): the replay's clock and the twin keep drawing.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QDialog

from telesim_gui.core.recording.timeline import Marker, ReplayTimeline
from telesim_gui.core.study.records import StudyEvent
from telesim_gui.ui.replay.correctable import why_not_correctable

try:  # the corrections are the study's part (another module of the project)
    from telesim_gui.core.study.corrections import chain_ends, corrections_for, study_folder_of
    from telesim_gui.ui.replay.correction_dialog import CorrectionDialog
except ImportError:  # an install without them: the events are shown, not corrected
    chain_ends = corrections_for = study_folder_of = CorrectionDialog = None


class EventCorrections(QObject):
    changed = Signal(object)  # dict: superseded event_id -> the correction with the last word
    corrected = Signal(object)  # the new StudyEvent, once the dialog recorded it
    failed = Signal(str)  # one line for people

    def __init__(self, timeline: ReplayTimeline, parent=None) -> None:
        super().__init__(parent)
        self.timeline = timeline
        self.study_folder = None
        if study_folder_of is not None:
            self.study_folder = study_folder_of(timeline.path, timeline.metadata)
        self.session_id = timeline.metadata.get("session") or next(
            (e.session_id for _, e in timeline.events), "")
        self.corrections: dict[int, StudyEvent] = {}
        self.dialog = None  # the CorrectionDialog while it is open

    def why_not(self) -> str | None:
        """Why this recording's events cannot be corrected here, or None if they can."""
        if CorrectionDialog is None:
            return "corrections are not part of this installation"
        if self.study_folder is None:
            return ("this recording is not a study phase's (in <study>/sessions/<session>/ with its journal): "
                    "its events can be looked at, not corrected")
        if not self.timeline.markers:
            return "this recording has no study events"
        return None

    def refresh(self) -> dict[int, StudyEvent]:
        """The corrections now (the recording's own, then the journal's on top); `changed`."""
        found: dict[int, StudyEvent] = {}
        if chain_ends is not None:
            found.update(chain_ends([e for _, e in self.timeline.events]))
        if self.study_folder is not None and corrections_for is not None:
            try:
                found.update(corrections_for(self.study_folder, self.session_id))
            except ValueError as exc:  # JournalUnreadable: the recording still replays
                self.failed.emit(f"{self.study_folder}: the study's corrections cannot be read ({exc})")
        self.corrections = found
        self.changed.emit(found)
        return found

    def open_dialog(self, marker: Marker, parent) -> bool:
        """The CorrectionDialog for `marker`'s event (the newest of its corrections); False, and
        `failed` saying why, if it cannot be corrected here."""
        why = self.why_not() or why_not_correctable(marker.event if marker is not None else None)
        if why is not None:
            self.failed.emit(why)
            return False
        self.dialog = CorrectionDialog(marker.event, self.study_folder, parent)
        self.dialog.finished.connect(self._finished)
        self.dialog.open()
        return True

    def _finished(self, result: int) -> None:
        dialog, self.dialog = self.dialog, None
        if dialog is None:
            return
        dialog.deleteLater()
        if result == QDialog.DialogCode.Accepted.value and dialog.correction is not None:
            self.refresh()
            self.corrected.emit(dialog.correction)
