"""An experimenter's event corrections in the journal: a new row that supersedes the old one
(never an edit), chains resolved to the newest, withdrawals, refusals in one sentence, and a
journal of the previous schema migrated with everything it held."""

from __future__ import annotations

import sqlite3
from datetime import datetime
from pathlib import Path

import pytest

from telesim_gui.core.study import journal_schema
from telesim_gui.core.study.corrections import (
    chain_ends,
    correct_event,
    corrections_for,
    study_folder_of,
)
from telesim_gui.core.study.journal import FILENAME, StudyJournal
from telesim_gui.core.study.journal_schema import APPLICATION_ID, SCHEMA_VERSION
from telesim_gui.core.study.records import WITHDRAWN, Participant, StudyEvent, effective_events

WHEN = "2025-03-04T10:15:30.000+01:00"
CONTEXT = dict(participant_id="P01", condition="A", robot="ur3_t42", controller="Vive tracker")


def log(journal: StudyJournal, session_id: str, phase: str, event: str, t_s: float, **extra) -> StudyEvent:
    return journal.log(session_id=session_id, phase=phase, event=event, t_s=t_s, wall_time=WHEN,
                       **(CONTEXT | extra))


def build_study(folder: Path) -> tuple[str, dict[str, StudyEvent]]:
    """P01's session: a training phase the twin alone logged and a task phase the experimenter
    logged (the twin's one pick beside it), both ended; one task event undone.

        task (manual):   picks 3, places 2, drops 1, towers 1   (+ an undone collapse, an auto pick)
        training (auto): picks 2, places 1, drops 1
    """
    with StudyJournal.open(folder) as journal:
        journal.add_participant(Participant("P01", 1, consent=True), wall_time=WHEN)
        session = journal.start_session("P01", "pilot", "{}", ["A", "B"], wall_time=WHEN)
        ev: dict[str, StudyEvent] = {}
        run = journal.start_phase(session, 0, "A", "ur3_t42", "Vive tracker", "training", wall_time=WHEN)
        for name, kind, t, cube in (("t_start", "phase_start", 0.0, ""), ("t_pick1", "pick", 5.0, "front"),
                                    ("t_place", "place", 8.0, "front"), ("t_pick2", "pick", 12.0, "left"),
                                    ("t_drop", "drop", 14.0, "left"), ("t_end", "phase_end", 30.0, "")):
            source = "manual" if kind.startswith("phase_") else "auto"
            ev[name] = log(journal, session, "training", kind, t, source=source, cube=cube,
                           tower_index=1 if source == "auto" else None)
        journal.end_phase(run, 30.0, WHEN)
        run = journal.start_phase(session, 0, "A", "ur3_t42", "Vive tracker", "task", wall_time=WHEN)
        for name, kind, t in (("start", "phase_start", 0.0), ("pick1", "pick", 10.0), ("drop", "drop", 12.0),
                              ("pick2", "pick", 20.0), ("place1", "place", 25.0), ("pick3", "pick", 30.0),
                              ("place2", "place", 35.0), ("tower", "tower", 36.0), ("note", "note", 40.0)):
            tower = 1 if kind in ("pick", "place", "drop", "tower") else None
            ev[name] = log(journal, session, "task", kind, t, tower_index=tower,
                           note="cube slipped?" if kind == "note" else "")
        ev["auto_pick"] = log(journal, session, "task", "pick", 10.5, source="auto", cube="front", tower_index=1)
        ev["collapse"] = log(journal, session, "task", "collapse", 41.0, tower_index=1)
        ev["collapse"] = journal.undo_last(session, wall_time=WHEN)
        ev["end"] = log(journal, session, "task", "phase_end", 60.0)
        journal.end_phase(run, 60.0, WHEN)
    return session, ev


@pytest.fixture
def study(tmp_path):
    folder = tmp_path / "study"
    session, events = build_study(folder)
    journal = StudyJournal.open(folder)
    yield journal, session, events
    journal.close()


def raw_row(path: Path, event_id: int) -> dict:
    conn = sqlite3.connect(path)
    conn.row_factory = sqlite3.Row
    try:
        return dict(conn.execute("SELECT * FROM events WHERE event_id = ?", (event_id,)).fetchone())
    finally:
        conn.close()


def count_rows(path: Path) -> int:
    conn = sqlite3.connect(path)
    try:
        return conn.execute("SELECT count(*) FROM events").fetchone()[0]
    finally:
        conn.close()


# --- a correction round trip ---------------------------------------------------------------------

def test_a_correction_is_a_new_row_and_the_event_it_corrects_stays_as_it_was(study):
    journal, session, ev = study
    drop = ev["drop"]
    before = raw_row(journal.path, drop.event_id)
    new = correct_event(journal, drop.event_id, event="place", reason="the video shows it set down")
    assert new.event_id > max(e.event_id for e in journal.events(include_undone=True) if e != new)
    assert (new.supersedes, new.event, new.t_s, new.reason) == (drop.event_id, "place", 12.0,
                                                                 "the video shows it set down")
    # Everything else is the corrected event's; the correction was made now, not back then.
    same = ("session_id", "participant_id", "condition", "robot", "controller", "phase", "source", "cube",
            "tower_index", "note")
    assert {k: getattr(new, k) for k in same} == {k: getattr(drop, k) for k in same}
    assert datetime.fromisoformat(new.wall_time) > datetime.fromisoformat(WHEN)
    assert datetime.fromisoformat(new.wall_time).utcoffset() is not None
    assert raw_row(journal.path, drop.event_id) == before  # never an edit
    raw = raw_row(journal.path, new.event_id)  # committed: another connection reads it
    assert (raw["supersedes"], raw["reason"], raw["run_id"]) == (drop.event_id, "the video shows it set down",
                                                                 before["run_id"])
    assert journal.event(new.event_id) == new and journal.superseded_by(drop.event_id) == new
    effective = effective_events(journal.events(session))
    assert drop not in effective and new in effective
    assert [e.event_id for e in effective if e.phase == "task" and e.event == "place"] == [
        ev["place1"].event_id, ev["place2"].event_id, new.event_id]


def test_time_cube_and_tower_each_correct_alone(study):
    journal, _, ev = study
    moved = correct_event(journal, ev["pick2"].event_id, t_s=21.25, reason="the grasp closed later")
    assert (moved.event, moved.t_s, moved.cube, moved.tower_index) == ("pick", 21.25, "", 1)
    cubed = correct_event(journal, ev["t_pick1"].event_id, cube="right", tower_index=2, reason="wrong cube")
    assert (cubed.event, cubed.t_s, cubed.cube, cubed.tower_index, cubed.source) == ("pick", 5.0, "right", 2, "auto")
    # A note corrected keeps its text: the reason has a column of its own.
    renote = correct_event(journal, ev["note"].event_id, t_s=39.0, reason="said a second earlier")
    assert (renote.note, renote.reason) == ("cube slipped?", "said a second earlier")
    # A kind with no tower drops the tower it had.
    reset = correct_event(journal, ev["pick3"].event_id, event="reset", reason="the experimenter reset it")
    assert (reset.event, reset.tower_index) == ("reset", None)


def test_a_chain_of_corrections_resolves_to_the_newest(study, tmp_path):
    journal, session, ev = study
    drop = ev["drop"].event_id
    first = correct_event(journal, drop, event="place", reason="set down, not dropped")
    with pytest.raises(ValueError, match=f"already corrected: correct event {first.event_id} instead"):
        correct_event(journal, drop, event="collapse", reason="no, it collapsed")
    second = correct_event(journal, first.event_id, t_s=12.5, reason="a little later")
    third = correct_event(journal, second.event_id, event="collapse", reason="on a second look: it collapsed")
    # Asked about the oldest, the refusal names the newest, not the next link.
    with pytest.raises(ValueError, match=f"correct event {third.event_id} instead"):
        correct_event(journal, drop, t_s=1.0, reason="x")
    ends = {drop: third, first.event_id: third, second.event_id: third}
    assert chain_ends(journal.events(session)) == ends
    assert corrections_for(tmp_path / "study", session) == ends
    effective = effective_events(journal.events(session))
    assert [e.event_id for e in effective if e.event_id in (drop, first.event_id, second.event_id,
                                                             third.event_id)] == [third.event_id]
    assert (third.event, third.t_s, third.supersedes) == ("collapse", 12.5, second.event_id)


def test_a_withdrawal_is_never_counted_and_can_itself_be_corrected(study, tmp_path):
    journal, session, ev = study
    pick = ev["pick3"].event_id
    gone = correct_event(journal, pick, withdraw=True, reason="no pick in the video")
    assert (gone.event, gone.t_s, gone.supersedes) == (WITHDRAWN, 30.0, pick)
    effective = effective_events(journal.events(session))
    assert all(e.event_id not in (pick, gone.event_id) for e in effective)
    assert corrections_for(tmp_path / "study", session) == {pick: gone}
    with pytest.raises(ValueError, match="already says the event did not happen"):
        correct_event(journal, gone.event_id, withdraw=True, reason="really")
    with pytest.raises(ValueError, match="say which kind did happen"):
        correct_event(journal, gone.event_id, t_s=31.0, reason="it did, later")
    back = correct_event(journal, gone.event_id, event="pick", t_s=31.0, reason="it did happen, a second later")
    assert back in effective_events(journal.events(session))
    assert corrections_for(tmp_path / "study", session) == {pick: back, gone.event_id: back}


def test_with_no_correction_nothing_changes(study, tmp_path):
    journal, session, _ = study
    assert corrections_for(tmp_path / "study", session) == {}
    everything = journal.events(session)
    assert effective_events(everything) == everything  # undone ones are not in events() already


# --- refusals ------------------------------------------------------------------------------------

@pytest.mark.parametrize("target, changes, words", [
    (None, {"event": "place"}, "there is no event 9999 in this study's journal"),
    ("drop", {"withdraw": True, "event": "place"}, "a withdrawal takes no other change"),
    ("drop", {"withdraw": True, "t_s": 3.0}, "a withdrawal takes no other change"),
    ("drop", {"event": "place", "reason": ""}, "a correction needs a reason"),
    ("drop", {"event": "place", "reason": "   "}, "a correction needs a reason"),
    ("drop", {"event": "grab"}, "the new kind must be one of pick, place, drop, collapse, tower, reset, note"),
    ("drop", {"event": WITHDRAWN}, "the new kind must be one of"),
    ("drop", {"event": "phase_end"}, "cannot make an event a phase_end"),
    ("start", {"t_s": 1.0}, "is a phase_start, which marks the phase's run and cannot be corrected"),
    ("end", {"t_s": 50.0}, "is a phase_end"),
    ("collapse", {"event": "place"}, "was taken back with Undo"),
    ("drop", {}, "nothing to correct"),
    ("drop", {"event": "drop", "t_s": 12.0}, "nothing to correct"),
    ("drop", {"t_s": -1.0}, "finite number of seconds"),
    ("drop", {"t_s": float("nan")}, "finite number of seconds"),
    ("drop", {"t_s": 61.0}, "after the end of the phase, which ran 60 s"),
    ("note", {"tower_index": 2}, "a note has no tower"),
    ("drop", {"tower_index": 0}, "the tower must be a whole number from 1"),
    ("drop", {"cube": "left cube"}, "the cube must be a cube's name"),
])
def test_a_bad_correction_is_refused_in_one_sentence_and_writes_nothing(study, target, changes, words):
    journal, _, ev = study
    event_id = ev[target].event_id if target else 9999
    rows = count_rows(journal.path)
    with pytest.raises(ValueError, match=words) as refused:
        correct_event(journal, event_id, **({"reason": "checked"} | changes))
    assert "\n" not in str(refused.value) and "Traceback" not in str(refused.value)
    assert count_rows(journal.path) == rows


@pytest.mark.parametrize("changes", [{"event": "pick"}, {"t_s": 20.0}, {"withdraw": True}])
def test_the_twins_assist_marks_are_its_own_log_and_never_corrected(study, changes):
    journal, session, _ = study
    mark = log(journal, session, "task", "assist_start", 18.0, source="auto", cube="left")
    rows = count_rows(journal.path)
    with pytest.raises(ValueError, match="is the twin's assist_start: when the twin helped is the app's own log"):
        correct_event(journal, mark.event_id, **({"reason": "checked"} | changes))
    assert count_rows(journal.path) == rows


def test_an_event_of_a_phase_still_running_is_left_to_undo(study):
    journal, session, _ = study
    journal.start_phase(session, 1, "B", "ur3_t42", "mouse", "training", wall_time=WHEN)
    pick = log(journal, session, "training", "pick", 3.0, condition="B", controller="mouse")
    with pytest.raises(ValueError, match="still running: correct it once the phase has ended"):
        correct_event(journal, pick.event_id, event="place", reason="checked")
    assert journal.undo_last(session) is not None  # Undo is unchanged


# --- the journal's schema ------------------------------------------------------------------------

def old_journal(path: Path) -> None:
    """A journal as schema 1 wrote it (raw SQL with that schema's own statements): a session with
    an ended task phase, its events, one undone, and an answer."""
    path.parent.mkdir(parents=True, exist_ok=True)
    conn = sqlite3.connect(path, isolation_level=None)
    conn.executescript(f"PRAGMA journal_mode=WAL;BEGIN;{journal_schema.SCHEMA}"
                       f"PRAGMA application_id={APPLICATION_ID};PRAGMA user_version=1;COMMIT;")
    assert "supersedes" not in {r[1] for r in conn.execute("PRAGMA table_info(events)")}
    conn.executescript(f"""
        INSERT INTO participants VALUES ('P01', 1, 1, '{WHEN}');
        INSERT INTO sessions (session_id, participant_id, protocol, protocol_json, condition_order, started,
                              state) VALUES ('S1', 'P01', 'pilot', '{{}}', '["A"]', '{WHEN}', 'closed');
        INSERT INTO phase_runs (session_id, participant_id, condition_index, condition, robot, controller, phase,
                                duration_s, seq, state, started, ended)
            VALUES ('S1', 'P01', 0, 'A', 'ur3_t42', 'vive', 'task', 60.0, 5, 'ended', '{WHEN}', '{WHEN}');
        INSERT INTO events (session_id, run_id, participant_id, condition, robot, controller, phase, event, t_s,
                            wall_time, source, cube, tower_index, note, by_app, undone, undone_at) VALUES
            ('S1', 1, 'P01', 'A', 'ur3_t42', 'vive', 'task', 'phase_start', 0.0, '{WHEN}', 'manual', '', NULL, '', 0, 0, NULL),
            ('S1', 1, 'P01', 'A', 'ur3_t42', 'vive', 'task', 'pick', 10.0, '{WHEN}', 'manual', '', 1, '', 0, 0, NULL),
            ('S1', 1, 'P01', 'A', 'ur3_t42', 'vive', 'task', 'drop', 12.0, '{WHEN}', 'manual', '', 1, '', 0, 0, NULL),
            ('S1', 1, 'P01', 'A', 'ur3_t42', 'vive', 'task', 'pick', 20.0, '{WHEN}', 'auto', 'front', 1, '', 0, 1, '{WHEN}'),
            ('S1', 1, 'P01', 'A', 'ur3_t42', 'vive', 'task', 'phase_end', 60.0, '{WHEN}', 'manual', '', NULL, '', 1, 0, NULL);
        INSERT INTO answers (participant_id, condition, item, value, session_id, wall_time)
            VALUES ('P01', 'A', 'seq', '5', 'S1', '{WHEN}');
    """)
    conn.close()


def dump(path: Path) -> dict[str, list[tuple]]:
    conn = sqlite3.connect(path)
    try:
        return {t: conn.execute(f"SELECT * FROM {t} ORDER BY rowid").fetchall()
                for t in ("participants", "sessions", "phase_runs", "events", "answers")}
    finally:
        conn.close()


def shape(path: Path) -> tuple:
    conn = sqlite3.connect(path)
    try:
        columns = [tuple(r) for r in conn.execute("PRAGMA table_info(events)")]
        indexes = sorted((r[1], r[2]) for r in conn.execute("PRAGMA index_list(events)"))
        return columns, indexes, conn.execute("PRAGMA user_version").fetchone()[0]
    finally:
        conn.close()


def test_a_journal_of_the_previous_schema_migrates_and_keeps_everything(tmp_path):
    path = tmp_path / "old" / FILENAME
    old_journal(path)
    before = dump(path)
    with StudyJournal.open(path.parent) as journal:
        assert journal.schema_version == SCHEMA_VERSION == 2
        events = journal.events(include_undone=True)
        assert [(e.event, e.undone, e.supersedes, e.reason) for e in events] == [
            ("phase_start", False, None, ""), ("pick", False, None, ""), ("drop", False, None, ""),
            ("pick", True, None, ""), ("phase_end", False, None, "")]
        fixed = correct_event(journal, 3, event="place", reason="set down")
    after = dump(path)
    # Every row as it was, with the two new columns empty; the correction is the one new row.
    assert {t: rows for t, rows in after.items() if t != "events"} == {t: r for t, r in before.items() if t != "events"}
    assert [row[:-2] for row in after["events"][:-1]] == before["events"]
    assert [row[-2:] for row in after["events"][:-1]] == [(None, "")] * 5
    assert after["events"][-1][0] == fixed.event_id == 6
    # A migrated journal is shaped exactly like a new one.
    with StudyJournal.open(tmp_path / "new"):
        pass
    assert shape(path) == shape(tmp_path / "new" / FILENAME)
    assert ("events_supersedes", 1) in shape(path)[1]  # unique: one event is superseded once


def test_opening_a_migrated_journal_again_migrates_nothing(tmp_path):
    path = tmp_path / "old" / FILENAME
    old_journal(path)
    StudyJournal.open(path.parent).close()
    migrated = dump(path)
    # As a second process that read version 1 before the first one migrated would: the version
    # read again under the write lock says there is nothing left to do.
    conn = sqlite3.connect(path, isolation_level=None)
    journal_schema._migrate(conn)
    conn.close()
    StudyJournal.open(path.parent).close()
    assert dump(path) == migrated and shape(path)[2] == SCHEMA_VERSION


def test_a_journal_of_the_previous_schema_on_read_only_media_is_read_as_it_is(tmp_path):
    from tests.study.disks import read_only_view

    path = tmp_path / "old" / FILENAME
    old_journal(path)
    conn = sqlite3.connect(path)  # fold the WAL in, as a closed app leaves it
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.close()
    data = path.read_bytes()
    with read_only_view(path.parent, tmp_path / "dvd") as media:
        with StudyJournal.open_to_read(media) as journal:
            assert journal.read_only and journal.schema_version == 1
            events = journal.events()
            assert [e.event for e in events] == ["phase_start", "pick", "drop", "phase_end"]
            assert all(e.supersedes is None for e in events)
            assert journal.superseded_by(3) is None
        assert corrections_for(media, "S1") == {}
    assert path.read_bytes() == data


# --- another process ------------------------------------------------------------------------------

def test_a_correction_from_another_process_while_the_window_logs_on(study, tmp_path):
    import subprocess
    import sys

    journal, session, ev = study  # held open, as the window's live study holds it
    journal.start_phase(session, 1, "B", "ur3_t42", "mouse", "task", wall_time=WHEN)
    log(journal, session, "task", "pick", 1.0, condition="B", controller="mouse")
    done = subprocess.run([sys.executable, "-m", "telesim_gui", "study", "correct", str(tmp_path / "study"),
                           str(ev["drop"].event_id), "--kind", "place", "--reason", "checked on the video"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    later = log(journal, session, "task", "place", 2.0, condition="B", controller="mouse")
    fixed = journal.superseded_by(ev["drop"].event_id)
    assert fixed is not None and fixed.event == "place" and fixed.event_id < later.event_id
    assert f"event {fixed.event_id} supersedes event {ev['drop'].event_id}" in done.stdout


# --- which study a recording belongs to ----------------------------------------------------------

def test_a_phase_recording_names_its_study_folder(tmp_path):
    study = tmp_path / "lab" / "study"
    StudyJournal.open(study).close()
    session = "P01-20250304T101530"
    recording = study / "sessions" / session / "A-task-101530.mcap"
    meta = {"session": session, "participant": "P01", "condition": "A", "phase": "task", "start_ns": "1"}
    assert study_folder_of(recording, meta) == study
    assert study_folder_of(recording, meta | {"session": "P02-20250304T101530"}) is None
    assert study_folder_of(recording, {k: v for k, v in meta.items() if k != "phase"}) is None
    assert study_folder_of(tmp_path / "elsewhere" / "run.mcap", meta) is None
    assert study_folder_of(study / session / "A-task-101530.mcap", meta) is None  # not under sessions/
    (study / FILENAME).unlink()
    assert study_folder_of(recording, meta) is None  # the journal is gone
