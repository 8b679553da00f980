"""Export… from the window: events.csv, sessions.csv and questionnaire.csv for the whole study
and for the session on screen, from the journal (which stays the only raw copy).

The whole study goes to the chosen folder itself, where `telesim-gui analyze` and the Analysis
window look for it; each session to sessions/<session_id>/ beneath, so the two never mix.
A disk that refuses the files is a StudyDiskFault naming the folder (export_journal.py).
sessions.csv's `assistance` column is each condition's mode from the protocol the session was run
with, as `telesim-gui export` writes it (it was left empty here: a study of shared autonomy
exported from the window could not be analysed by mode).
"""

from __future__ import annotations

from pathlib import Path

from telesim_gui.core.study.export_journal import assistance_modes, export_fault
from telesim_gui.core.study.exports import export_study
from telesim_gui.core.study.journal import StudyJournal

EXPORTS_DIR = "exports"  # inside the study folder
ANALYSIS_DIR = "analysis"


def export_start(folder: Path) -> Path:
    """Where Export… opens its folder dialog: `folder`, created if it can be (a dialog opened on a
    folder that does not exist offers no Choose until one is made), else its nearest existing
    parent (a read-only study: the experimenter picks somewhere writable)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return folder
    except OSError:
        return nearest_existing(folder)


def nearest_existing(folder: Path) -> Path:
    """`folder` or its nearest parent that exists: a folder dialog opened there offers Choose."""
    return next((p for p in (folder, *folder.parents) if p.is_dir()), Path.home())


def export_whole_study(journal: StudyJournal, out_dir: Path) -> list[Path]:
    try:
        return export_study(Path(out_dir), journal.events(), journal.phase_runs(), journal.answers(),
                            modes=assistance_modes(journal.sessions()))
    except OSError as exc:
        raise export_fault(exc, out_dir) from None


def export_session(journal: StudyJournal, session_id: str, out_dir: Path) -> list[Path]:
    session = journal.session(session_id)
    try:
        return export_study(Path(out_dir), journal.events(session_id), journal.phase_runs(session_id),
                            journal.answers(session.participant_id), modes=assistance_modes([session]))
    except OSError as exc:
        raise export_fault(exc, out_dir) from None


def export_all(journal: StudyJournal, out_dir: Path, session_id: str | None = None) -> list[Path]:
    """The study's three files in `out_dir`, and the session's in out_dir/sessions/<id>/."""
    written = export_whole_study(journal, out_dir)
    if session_id is not None:
        written += export_session(journal, session_id, Path(out_dir) / "sessions" / session_id)
    return written
