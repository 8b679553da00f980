"""An experimenter's corrections of logged events (issue 16): a doubtful event, checked against
the video, is corrected by a new event that supersedes it — never by an edit.

A correction is an event row of its own in the journal: `supersedes` names the event it
replaces, `reason` says why, `wall_time` is when the correction was made. Everything else it
copies from the event it corrects — session, participant, condition, phase, phase run, source
and note — and then changes what the experimenter asked: the kind, the time in the phase, the
cube, the tower. "It did not happen" is a correction of kind `withdrawn` (records.WITHDRAWN),
which is never counted, shown or exported as an event. A correction can be corrected in turn
(a withdrawal too, to say what did happen); a chain ends at its newest link, and only that one
counts (records.effective_events).

The source is the corrected event's, not "manual": the source rule counts one stream per
phase (docs/study-metrics.md), and a correction of one of the twin's detections must stay in
the twin's stream — as "manual" it would switch a phase the experimenter never logged over to
a count of that one correction alone. That a row is a correction is what `supersedes` says.

Corrections are made after the fact (from the replay window or `telesim-gui study correct`),
possibly in another process while the window's study goes on: the journal is SQLite in WAL
mode, opened here as the window opens it, and the checks and the new row are one transaction
under SQLite's write lock, so two corrections of one event cannot both land. An event of a
phase still running is refused: the Study dock counts that phase in memory, and its Undo is
the way to take back the experimenter's last event meanwhile.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from telesim_gui.core.study.journal import PhaseRunRecord, StudyJournal, journal_path
from telesim_gui.core.study.records import EVENT_KINDS, TASK_EVENTS, WITHDRAWN, StudyEvent

PHASE_BOUNDARIES = ("phase_start", "phase_end")
# What a correction may say: not a phase's boundaries, nor the twin's own assistance marks (when
# it helped is a log of the app's behaviour, not an observation an experimenter revises).
CORRECTABLE = tuple(k for k in EVENT_KINDS if k not in PHASE_BOUNDARIES and not k.startswith("assist_"))
CUBE_NAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")  # the names of a profile's task layout
T_S_SLACK = 1e-3  # s: an event logged at the very end of a phase may read a hair past its duration


def correct_event(journal: StudyJournal, event_id: int, *, event: str | None = None, t_s: float | None = None,
                  cube: str | None = None, tower_index: int | None = None, withdraw: bool = False,
                  reason: str, wall_time: str | None = None) -> StudyEvent:
    """Record a correction of event `event_id` and return it (its own new event_id).

    Give what changes — `event` (a kind of CORRECTABLE), `t_s` (seconds into its phase), `cube`
    ("" for none), `tower_index` (from 1) — or `withdraw=True` alone for an event that did not
    happen; `reason` is required. ValueError, one sentence saying what is wrong, for a request
    that cannot be recorded; nothing is written then."""
    why = _checked_request(event_id, event, t_s, cube, tower_index, withdraw, reason)
    with journal.transaction():
        old, run = _correctable(journal, event_id)
        if cube:
            _check_cube(cube, old)
        values = _corrected(old, run, event, t_s, cube, tower_index, withdraw)
        return journal.record_correction(event_id, **values, reason=why, wall_time=wall_time)


def _checked_request(event_id, event, t_s, cube, tower_index, withdraw, reason) -> str:
    """The request's own mistakes, before the journal is asked; returns the reason, trimmed."""
    if isinstance(event_id, bool) or not isinstance(event_id, int):
        raise ValueError(f"the event to correct is named by its whole-number event_id (got {event_id!r})")
    why = reason.strip() if isinstance(reason, str) else ""
    if not why:
        raise ValueError("a correction needs a reason: say why the event is corrected "
                         "(what the video shows, for instance)")
    if not isinstance(withdraw, bool):
        raise ValueError(f"withdraw is True or False (got {withdraw!r})")
    if withdraw and any(v is not None for v in (event, t_s, cube, tower_index)):
        raise ValueError("a withdrawal takes no other change: an event that did not happen has no new "
                         "kind, time, cube or tower")
    if event is not None and event not in CORRECTABLE:
        if event in PHASE_BOUNDARIES:
            raise ValueError(f"a correction cannot make an event a {event}: phase boundaries are the app's")
        raise ValueError(f"the new kind must be one of {', '.join(CORRECTABLE)} (got {event!r})")
    if t_s is not None and (isinstance(t_s, bool) or not isinstance(t_s, int | float)
                            or not math.isfinite(t_s) or t_s < 0):
        raise ValueError(f"the new time must be a finite number of seconds ≥ 0 into the phase (got {t_s!r})")
    if cube is not None and cube != "" and not (isinstance(cube, str) and CUBE_NAME.match(cube)):
        raise ValueError(f"the cube must be a cube's name from the task layout, such as front "
                         f"(letters, digits, - _ .), or empty for none (got {cube!r})")
    if tower_index is not None and (isinstance(tower_index, bool) or not isinstance(tower_index, int)
                                    or tower_index < 1):
        raise ValueError(f"the tower must be a whole number from 1 (got {tower_index!r})")
    return why


def task_cubes(robot: str) -> tuple[str, ...] | None:
    """The cube names of the task layout of the robot profile `robot` (a phase's robot: a name
    or a file), or None where that profile cannot be read here (moved, edited since)."""
    from telesim_gui.core.config.loader import parse_profile
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import resolve

    try:
        path, _, variant = resolve(robot)
        return tuple(c.name for c in parse_profile(path, variant).task.cubes)
    except (ProfileInvalid, OSError, ValueError):
        return None


def _check_cube(cube: str, old: StudyEvent) -> None:
    """A cube of the event's task: the cubes of its phase's robot profile. Where that profile
    cannot be read, the name's form (checked before) is all that can be said."""
    cubes = task_cubes(old.robot) if old.robot else None
    if cubes is not None and cube not in cubes:
        raise ValueError(f"there is no cube {cube!r} in the task of {old.robot} (its cubes: "
                         f"{', '.join(cubes)}); give one of them, or an empty cube for none")


def _correctable(journal: StudyJournal, event_id: int) -> tuple[StudyEvent, PhaseRunRecord | None]:
    """The event and its phase run, if it is one a correction may replace now; ValueError
    saying why not."""
    old = journal.event(event_id)
    if old is None:
        raise ValueError(f"there is no event {event_id} in this study's journal")
    if old.undone:
        raise ValueError(f"event {event_id} was taken back with Undo: it does not count, so there is "
                         "nothing to correct")
    if old.event in PHASE_BOUNDARIES:
        raise ValueError(f"event {event_id} is a {old.event}, which marks the phase's run and cannot be corrected")
    if old.event.startswith("assist_"):
        raise ValueError(f"event {event_id} is the twin's {old.event}: when the twin helped is the app's own log, "
                         "not an observation to correct")
    newer = journal.superseded_by(event_id)
    if newer is not None:
        while (next_one := journal.superseded_by(newer.event_id)) is not None:
            newer = next_one
        raise ValueError(f"event {event_id} was already corrected: correct event {newer.event_id} instead "
                         "(the newest of its corrections)")
    run = journal.run_of(event_id)
    if run is not None and run.state == "running":
        raise ValueError(f"event {event_id} is in a phase that is still running: correct it once the phase "
                         "has ended (meanwhile Undo takes back the experimenter's last event)")
    return old, run


def _corrected(old: StudyEvent, run: PhaseRunRecord | None, event: str | None, t_s: float | None,
               cube: str | None, tower_index: int | None, withdraw: bool) -> dict:
    """The correction's kind, time, cube and tower; ValueError if it changes nothing or does
    not fit the event's phase."""
    if withdraw:
        if old.event == WITHDRAWN:
            raise ValueError(f"event {old.event_id} already says the event did not happen: to say it did, "
                             "correct it with the kind that happened")
        return {"event": WITHDRAWN, "t_s": old.t_s, "cube": old.cube, "tower_index": old.tower_index}
    if old.event == WITHDRAWN and event is None:
        raise ValueError(f"event {old.event_id} is a withdrawal: to restore the event, say which kind "
                         "did happen")
    kind = event or old.event
    if tower_index is not None and kind not in TASK_EVENTS:
        raise ValueError(f"a {kind} has no tower: only {', '.join(TASK_EVENTS)} events belong to one")
    new = {"event": kind, "t_s": float(old.t_s if t_s is None else t_s), "cube": old.cube if cube is None else cube,
           "tower_index": tower_index if tower_index is not None
           else (old.tower_index if kind in TASK_EVENTS else None)}
    if (new["event"], new["t_s"], new["cube"], new["tower_index"]) == (old.event, old.t_s, old.cube,
                                                                      old.tower_index):
        raise ValueError(f"nothing to correct: give a kind, time, cube or tower that differs from event "
                         f"{old.event_id}'s, or withdraw it")
    if t_s is not None and run is not None and t_s > run.run.duration_s + T_S_SLACK:
        raise ValueError(f"the new time {t_s:g} s is after the end of the phase, which ran "
                         f"{run.run.duration_s:g} s")
    return new


def chain_ends(events: list[StudyEvent]) -> dict[int, StudyEvent]:
    """Each superseded event_id → the correction that finally supersedes it (the newest of its
    chain: a withdrawal, if the last word was that it did not happen). Undone rows play no part."""
    by_old = {e.supersedes: e for e in events if e.supersedes is not None and not e.undone}
    ends = {}
    for old_id, newer in by_old.items():
        # A correction's event_id is always above the one it supersedes: every chain ends.
        while newer.event_id in by_old:
            newer = by_old[newer.event_id]
        ends[old_id] = newer
    return ends


def corrections_for(study_folder: Path, session_id: str) -> dict[int, StudyEvent]:
    """The corrections of one session's events, as chain_ends() gives them; {} if none.
    JournalUnreadable (a ValueError) if the folder has no readable journal."""
    with StudyJournal.open_to_read(study_folder) as journal:
        return chain_ends(journal.events(session_id))


def study_folder_of(recording_path: Path, metadata: dict) -> Path | None:
    """The study folder a phase's recording belongs to, if it is in one: a study phase records to
    `<study>/sessions/<session>/<condition>-<phase>-<HHMMSS>.mcap` with the session, participant,
    condition and phase in its metadata. None for any other recording, or if the journal is gone."""
    session = metadata.get("session")
    if not session or not all(metadata.get(k) for k in ("participant", "condition", "phase")):
        return None
    session_dir = Path(recording_path).absolute().parent
    # A session ID is letters, digits and - _ . only, so the folder is named exactly like it.
    if session_dir.name != session or session_dir.parent.name != "sessions":
        return None
    study = session_dir.parent.parent
    return study if journal_path(study).is_file() else None


def event_text(e: StudyEvent) -> str:
    """One event in words, as a person checking it wants it: `drop at 12.345 s into the task
    phase (cube front, tower 1, the twin's)`."""
    what = "did not happen (withdrawn)" if e.event == WITHDRAWN else e.event
    details = [f"cube {e.cube}"] if e.cube else []
    if e.tower_index is not None:
        details.append(f"tower {e.tower_index}")
    details.append("the twin's" if e.source == "auto" else "the experimenter's")
    if e.supersedes is not None:
        details.append(f"corrects event {e.supersedes}")
    return f"{what} at {e.t_s:.3f} s into the {e.phase} phase ({', '.join(details)})"
