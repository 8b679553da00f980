"""The study journal: durable settings, what each table keeps, undo that marks and never deletes,
pseudonymous participants, and files that are not journals refused without being touched."""

from __future__ import annotations

import json
import re
import sqlite3
from pathlib import Path

import pytest

from telesim_gui.core.study.journal import FILENAME, JournalUnreadable, StudyJournal
from telesim_gui.core.study.journal_schema import APPLICATION_ID, SCHEMA_VERSION
from telesim_gui.core.study.records import EVENT_COLUMNS, Answer, Participant

WHEN = "2025-03-04T10:15:30.000+01:00"


@pytest.fixture
def journal(tmp_path):
    j = StudyJournal.open(tmp_path / "study")
    yield j
    j.close()


def new_session(journal: StudyJournal, pid: str = "P01", number: int = 1) -> str:
    journal.add_participant(Participant(pid, number, consent=True))
    return journal.start_session(pid, "pilot", "{}", ["A", "B"], wall_time=WHEN)


def log(journal: StudyJournal, session_id: str, event: str, t_s: float = 1.0, **extra):
    fields = dict(session_id=session_id, participant_id=session_id.split("-")[0], condition="A",
                  robot="ur3_t42", controller="Vive tracker", phase="task", event=event, t_s=t_s)
    return journal.log(**(fields | extra))


def other_connection(path: Path) -> sqlite3.Connection:
    conn = sqlite3.connect(path)
    conn.row_factory = sqlite3.Row
    return conn


def test_the_journal_is_one_wal_file_per_study_folder_with_its_schema_version(tmp_path, journal):
    assert journal.path == tmp_path / "study" / FILENAME and journal.path.is_file()
    assert journal._conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert journal._conn.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
    conn = other_connection(journal.path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID


def test_each_logged_event_is_committed_when_log_returns(journal):
    session_id = new_session(journal)
    journal.start_phase(session_id, 0, "A", "ur3_t42", "Vive tracker", "task")
    first = log(journal, session_id, "phase_start", 0.0)
    second = log(journal, session_id, "pick", 12.3456, cube="left", tower_index=1, note="slow")
    assert second.event_id > first.event_id
    # Another connection (another process, after a crash) sees it without any close or commit.
    row = other_connection(journal.path).execute("SELECT * FROM events WHERE event_id = ?",
                                                 (second.event_id,)).fetchone()
    assert {k: row[k] for k in EVENT_COLUMNS} == {k: getattr(second, k) for k in EVENT_COLUMNS}
    assert (row["t_s"], row["cube"], row["tower_index"], row["note"]) == (12.3456, "left", 1, "slow")
    assert journal.events(session_id) == [first, second]


@pytest.mark.parametrize("bad, words", [
    ({"event": "grab"}, "event must be one of"),
    ({"source": "camera"}, "source must be manual or auto"),
    ({"phase": "warmup"}, "phase must be one of"),
    ({"t_s": float("nan")}, "t_s must be"),
    ({"t_s": -1.0}, "t_s must be"),
])
def test_an_event_that_is_not_one_is_refused_and_not_stored(journal, bad, words):
    session_id = new_session(journal)
    with pytest.raises(ValueError, match=words):
        log(journal, session_id, **({"event": "pick"} | bad))
    assert journal.events(session_id, include_undone=True) == []


def test_undo_marks_the_last_manual_event_of_the_running_phase_and_deletes_nothing(journal):
    session_id = new_session(journal)
    training = journal.start_phase(session_id, 0, "A", "ur3_t42", "Vive tracker", "training")
    old = log(journal, session_id, "pick", phase="training")
    journal.end_phase(training, 60.0)
    journal.start_phase(session_id, 0, "A", "ur3_t42", "Vive tracker", "task")
    log(journal, session_id, "phase_start", 0.0)
    pick = log(journal, session_id, "pick", 1.0)
    place = log(journal, session_id, "place", 2.0)
    log(journal, session_id, "drop", 3.0, source="auto")
    log(journal, session_id, "note", 4.0, note="written by the app", by_app=True)

    undone = journal.undo_last(session_id)
    assert undone is not None and undone.event_id == place.event_id and undone.undone
    assert journal.undo_last(session_id).event_id == pick.event_id  # type: ignore[union-attr]
    # The twin's events, the app's notes, phase boundaries and other phases are never taken back.
    assert journal.undo_last(session_id) is None
    kept = [(e.event, e.source) for e in journal.events(session_id)]
    assert kept == [("pick", "manual"), ("phase_start", "manual"), ("drop", "auto"), ("note", "manual")]
    everything = journal.events(session_id, include_undone=True)
    assert len(everything) == 6 and {e.event_id for e in everything if e.undone} == {pick.event_id, place.event_id}
    assert old in journal.events(session_id)


def test_participants_are_pseudonymous_and_never_registered_twice(journal):
    p = journal.add_participant(Participant("P07", 7, consent=True, answers={"age": "31", "gender": "female"}))
    assert p == Participant("P07", 7, True, {"age": "31", "gender": "female"})
    with pytest.raises(ValueError, match="already exists"):
        journal.add_participant(Participant("P07", 8))
    with pytest.raises(ValueError, match="already taken by 'P07'"):
        journal.add_participant(Participant("P08", 7))
    for bad_id in ("Jane Doe", "", "P07,1", "x" * 40):
        with pytest.raises(ValueError, match="participant ID"):
            journal.add_participant(Participant(bad_id, 9))
    with pytest.raises(ValueError, match="from 1"):
        journal.add_participant(Participant("P00", 0))
    assert [x.participant_id for x in journal.participants()] == ["P07"]
    journal.set_consent("P07", False)
    assert journal.participant("P07").consent is False  # type: ignore[union-attr]
    # No column anywhere could hold a person's name.
    tables = [r[0] for r in journal._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'"
                                                   " AND name NOT LIKE 'sqlite_%'")]
    columns = {c[1] for t in tables for c in journal._conn.execute(f"PRAGMA table_info({t})")}
    assert not {c for c in columns if "name" in c.lower()}


def test_a_corrected_answer_is_a_new_row_and_the_latest_one_counts(journal):
    session_id = new_session(journal, "P02", 2)
    journal.record_answer(Answer("P02", "", "age", "29"))
    journal.record_answer(Answer("P02", "A", "sus_1", "4"), session_id=session_id)
    journal.record_answer(Answer("P02", "", "age", "30"))
    assert journal.answers("P02") == [Answer("P02", "", "age", "30"), Answer("P02", "A", "sus_1", "4")]
    assert journal.participant("P02").answers == {"age": "30"}  # type: ignore[union-attr]
    assert journal._conn.execute("SELECT count(*) FROM answers").fetchone()[0] == 3


def test_the_seq_lands_on_the_conditions_phase_runs_and_in_the_answers(journal):
    session_id = new_session(journal)
    for phase in ("training", "task"):
        run = journal.start_phase(session_id, 0, "A", "ur3_t42", "Vive tracker", phase)
        journal.end_phase(run, 60.0)
    journal.set_seq(session_id, "A", 6)
    assert [(r.phase, r.duration_s, r.seq) for r in journal.phase_runs(session_id)] == [
        ("training", 60.0, 6), ("task", 60.0, 6)]
    assert Answer("P01", "A", "seq", "6") in journal.answers()
    for bad in (0, 8, "5", True):
        with pytest.raises(ValueError, match="SEQ"):
            journal.set_seq(session_id, "A", bad)  # type: ignore[arg-type]


def test_sessions_are_named_after_the_participant_and_the_start_time(journal):
    first = new_session(journal, "P03", 3)
    second = journal.start_session("P03", "pilot", "{}", ["B", "A"], wall_time=WHEN)
    assert first == "P03-20250304T101530" and second == "P03-20250304T101530-2"
    assert json.loads(json.dumps(journal.session(second).condition_order)) == ["B", "A"]
    with pytest.raises(ValueError, match="no participant 'P99'"):
        journal.start_session("P99", "pilot", "{}", ["A"])


def test_an_open_session_is_listed_until_closed_and_closing_ends_a_running_phase(journal):
    session_id = new_session(journal)
    run = journal.start_phase(session_id, 0, "A", "ur3_t42", "Vive tracker", "task")
    log(journal, session_id, "phase_start", 0.0)
    log(journal, session_id, "pick", 41.5)
    journal.checkpoint_phase(run, 40.0, paused=False)
    assert [s.session_id for s in journal.open_sessions()] == [session_id]
    journal.close_session(session_id, "participant left")
    assert journal.open_sessions() == []
    record = journal.session(session_id)
    assert (record.state, record.close_reason, record.ended is not None) == ("closed", "participant left", True)
    end = journal.events(session_id)[-1]
    assert (end.event, end.t_s, end.note) == ("phase_end", 41.5, "participant left")
    assert [r.duration_s for r in journal.phase_runs(session_id)] == [41.5]


def test_an_error_inside_a_transaction_leaves_nothing_behind(journal):
    session_id = new_session(journal)
    with pytest.raises(RuntimeError), journal.transaction():
        log(journal, session_id, "pick")
        raise RuntimeError("the panel crashed mid-way")
    assert journal.events(session_id, include_undone=True) == []
    assert log(journal, session_id, "pick").event == "pick"  # and the journal still works


# --- files that are not journals ------------------------------------------------------------


def sqlite_file(path: Path, *statements: str) -> Path:
    conn = sqlite3.connect(path)
    for statement in statements:
        conn.execute(statement)
    conn.commit()
    conn.close()
    return path


def text_file(path: Path) -> Path:
    path.write_text("participant,event\nP01,pick\n")
    return path


def garbled_journal(path: Path) -> Path:
    j = StudyJournal.open(path)
    j.close()
    data = bytearray(path.read_bytes())
    data[100:] = b"\xde\xad" * ((len(data) - 100) // 2)  # a valid header, then pages of garbage
    path.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize("make, words", [
    (text_file, "not an SQLite database"),
    (lambda p: sqlite_file(p, "CREATE TABLE photos (id INTEGER)"), "not a study journal"),
    (lambda p: sqlite_file(p, f"PRAGMA application_id={APPLICATION_ID}", "CREATE TABLE t (x)",
                           "PRAGMA user_version=99"), "newer TELESIM-GUI"),
    (garbled_journal, "journal"),
], ids=["text", "other-sqlite", "newer", "garbled"])
def test_a_file_that_is_not_a_usable_journal_is_one_clear_error_and_left_untouched(tmp_path, make, words):
    path = make(tmp_path / FILENAME)
    before = path.read_bytes()
    with pytest.raises(JournalUnreadable) as caught:
        StudyJournal.open(tmp_path)
    message = str(caught.value)
    assert isinstance(caught.value, ValueError)
    assert len(message.splitlines()) == 1 and str(path.name) in message and words in message
    assert re.search(r"left untouched$", message)
    assert path.read_bytes() == before
