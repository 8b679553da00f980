"""From a study journal to the study files: per study in OUT/, per session in OUT/sessions/ID/.

Used by `telesim-gui export`, the window's Export button and the autopilot. The journal stays the
record; these files are views of it, written anew (atomically) each time. A disk that refuses
them (full, read-only, not there) is a StudyDiskFault naming OUT: the journal is untouched and
the export can be written again once there is room, or elsewhere.
"""

from __future__ import annotations

import json
from pathlib import Path

from telesim_gui.core.study import journal_faults as faults
from telesim_gui.core.study.exports import export_study
from telesim_gui.core.study.journal import StudyJournal

KEPT = "the journal is untouched, and the export can be written again"


def export_from_journal(journal: StudyJournal, out_dir: Path, source: str = "manual",
                        session_ids: list[str] | None = None) -> list[Path]:
    """Write the whole study's three files, then each session's; returns every path written."""
    out_dir = Path(out_dir)
    events = journal.events()
    runs = journal.phase_runs()
    answers = journal.answers()
    sessions = {s.session_id: s for s in journal.sessions()}
    modes = assistance_modes(sessions.values())
    try:
        written = export_study(out_dir, events, runs, answers, source, modes)
        for session_id in session_ids or list(sessions):
            participant = sessions[session_id].participant_id
            written += export_study(out_dir / "sessions" / session_id,
                                    [e for e in events if e.session_id == session_id],
                                    [r for r in runs if r.session_id == session_id],
                                    [a for a in answers if a.participant_id == participant], source, modes)
    except OSError as exc:
        raise export_fault(exc, out_dir) from None
    return written


def assistance_modes(sessions) -> dict[tuple[str, str], str]:
    """(session_id, condition) → the condition's assistance mode, from the protocol each session
    was run with (as the journal keeps it): `direct` where the condition says none."""
    modes = {}
    for record in sessions:
        try:
            conditions = json.loads(record.protocol_json).get("conditions", [])
        except (ValueError, AttributeError):  # not the protocol's JSON: the mode is not known
            continue
        for condition in conditions if isinstance(conditions, list) else []:
            if isinstance(condition, dict) and "name" in condition:
                assistance = condition.get("assistance") or "direct"
                mode = assistance.get("mode", "direct") if isinstance(assistance, dict) else str(assistance)
                modes[(record.session_id, condition["name"])] = mode
    return modes


def export_fault(exc: OSError, out_dir: Path) -> faults.StudyDiskFault:
    """An export's OSError as one line naming the folder written to and what to do."""
    return faults.from_os_error(exc, Path(out_dir), KEPT, faults.ANOTHER_EXPORT)
