"""The study files: columns as docs/study-exports.md has them, atomic writes, and reading them back."""

from __future__ import annotations

import csv
import os
import stat

import pytest

from telesim_gui.core.study.exports import (
    StudyFileError,
    export_study,
    read_study,
    write_csv,
    write_events,
)
from telesim_gui.core.study.records import Answer, PhaseRun, StudyEvent

# Copied from docs/study-exports.md on purpose: records.py's tuples must agree with the spec.
SPEC_EVENTS = ("event_id,session_id,participant_id,condition,robot,controller,phase,event,t_s,wall_time,"
               "source,cube,tower_index,note,supersedes")
SPEC_SESSIONS = ("session_id,participant_id,condition,robot,controller,phase,duration_s,picks,places,drops,"
                 "collapses,towers,placing_rate,dropping_rate,collapse_rate,still_in_place_rate,tower_times_s,seq,"
                 "assisted_s,assisted_share,assistance")
SPEC_QUESTIONNAIRE = "participant_id,condition,item,value"
WALL = "2024-05-06T10:00:00.000+02:00"


def ev(event_id, event, t, phase="task", source="manual", **kw) -> StudyEvent:
    return StudyEvent(event_id, "S1", "P1", "baxter_index", "baxter", "index", phase, event, t, WALL, source, **kw)


EVENTS = [ev(1, "phase_start", 0.0), ev(2, "pick", 12.5, cube="front"), ev(3, "place", 20.125, cube="front"),
          ev(4, "drop", 21.0, undone=True), ev(5, "pick", 30.0, cube="right"), ev(6, "place", 41.0, cube="right"),
          ev(7, "pick", 50.0, cube="left"), ev(8, "place", 60.0, cube="left"), ev(9, "tower", 61.5, tower_index=1),
          ev(10, "note", 62.0, note='stood up, said "é, ça va", then\nsat down'), ev(11, "phase_end", 600.0),
          ev(12, "pick", 12.7, source="auto", cube="front")]
RUNS = [PhaseRun("S1", "P1", "baxter_index", "baxter", "index", "training", 300.0, 4),
        PhaseRun("S1", "P1", "baxter_index", "baxter", "index", "task", 599.875, 4)]
ANSWERS = [Answer("P1", "", "age", "31"), Answer("P1", "", "gender", "female"),
           Answer("P1", "baxter_index", "seq", "4")]


def rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def test_headers_are_exactly_the_specs(tmp_path):
    export_study(tmp_path, EVENTS, RUNS, ANSWERS)
    for name, header in (("events.csv", SPEC_EVENTS), ("sessions.csv", SPEC_SESSIONS),
                         ("questionnaire.csv", SPEC_QUESTIONNAIRE)):
        assert (tmp_path / name).read_text(encoding="utf-8").splitlines()[0] == header


def test_events_csv_leaves_undone_events_out(tmp_path):
    export_study(tmp_path, EVENTS, RUNS, ANSWERS)
    events = rows(tmp_path / "events.csv")
    assert [int(r["event_id"]) for r in events] == [1, 2, 3, 5, 6, 7, 8, 9, 10, 11, 12]
    tower = next(r for r in events if r["event"] == "tower")
    assert (tower["t_s"], tower["tower_index"], tower["source"]) == ("61.5", "1", "manual")
    assert next(r for r in events if r["event"] == "pick")["tower_index"] == ""


def test_sessions_csv_holds_the_metrics_with_empty_cells_for_undefined_ones(tmp_path):
    many_towers = EVENTS + [ev(20, "tower", 200.0), ev(21, "tower", 450.25)]
    export_study(tmp_path, many_towers, RUNS, ANSWERS)
    training, task = rows(tmp_path / "sessions.csv")
    assert (training["phase"], training["picks"], training["placing_rate"], training["collapse_rate"]) == \
        ("training", "0", "", "")
    assert training["tower_times_s"] == "" and training["seq"] == "4"
    assert (task["picks"], task["places"], task["drops"], task["towers"]) == ("3", "3", "0", "3")
    assert (task["placing_rate"], task["dropping_rate"], task["collapse_rate"]) == ("1.0", "0.0", "0.0")
    assert task["tower_times_s"] == "61.5;138.5;250.25"
    assert task["duration_s"] == "599.875"


def test_a_missing_seq_is_an_empty_cell(tmp_path):
    export_study(tmp_path, [], [PhaseRun("S1", "P1", "c", "r", "k", "task", 600.0)], [])
    assert rows(tmp_path / "sessions.csv")[0]["seq"] == ""


def test_exports_read_back_to_the_same_records(tmp_path):
    export_study(tmp_path, EVENTS, RUNS, ANSWERS)
    study = read_study([tmp_path])
    assert study.events == [e for e in EVENTS if not e.undone]
    assert study.runs == RUNS
    assert study.answers == ANSWERS
    assert sorted(p.name for p in study.files) == ["events.csv", "questionnaire.csv", "sessions.csv"]


def test_nested_per_session_folders_and_plain_files_are_read_and_copies_count_once(tmp_path):
    other = [StudyEvent(1, "S2", "P2", "ur3", "ur3_t42", "senseglove", "task", "pick", 3.0, WALL)]
    export_study(tmp_path / "study" / "S1", EVENTS, RUNS, ANSWERS)
    export_study(tmp_path / "study" / "S2", other, [], [])
    export_study(tmp_path / "merged", EVENTS, RUNS, ANSWERS)  # the same rows again
    write_csv(tmp_path / "study" / "summary.csv", ("a",), [("1",)])  # an earlier analysis: not an input
    renamed = tmp_path / "p2_answers_export.csv"
    write_csv(renamed, ("participant_id", "condition", "item", "value"), [("P2", "", "age", "40")])
    study = read_study([tmp_path / "study", tmp_path / "merged", renamed, tmp_path / "merged" / "events.csv"])
    assert len(study.events) == 11 + 1
    assert {e.session_id for e in study.events} == {"S1", "S2"}
    assert Answer("P2", "", "age", "40") in study.answers and len(study.answers) == 4
    assert len(study.files) == 3 + 3 + 3 + 1  # merged/events.csv, named twice, is read once


def test_two_different_rows_for_one_event_are_a_conflict_named_by_file(tmp_path):
    export_study(tmp_path / "a", EVENTS, RUNS, ANSWERS)
    write_events(tmp_path / "b" / "events.csv", [ev(2, "drop", 12.5)])
    with pytest.raises(StudyFileError) as info:
        read_study([tmp_path])
    assert len(info.value.problems) == 1
    assert "events.csv" in str(info.value) and "S1/manual/2" in str(info.value)


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda text: text.replace(",pick,12.5,", ",pick,soon,"), "line 3, column t_s: 'soon' is not a number"),
    (lambda text: text.replace(",pick,12.5,", ",grab,12.5,"), "line 3, column event: 'grab' is not one of"),
    (lambda text: text.replace(",task,phase_start,", ",warmup,phase_start,"), "line 2, column phase"),
    (lambda text: text.replace("tower_index,", ""), "missing column(s) tower_index"),
    (lambda text: text.replace(",front,", ",front,extra,", 1), "line 3: 16 fields, the header has 15"),
    (lambda text: "", "empty, no header row"),
])
def test_a_corrupt_events_csv_gives_one_line_naming_file_line_and_column(tmp_path, edit, expected):
    export_study(tmp_path, EVENTS, RUNS, ANSWERS)
    path = tmp_path / "events.csv"
    path.write_text(edit(path.read_text(encoding="utf-8")), encoding="utf-8")
    with pytest.raises(ValueError) as info:
        read_study([tmp_path])
    assert isinstance(info.value, StudyFileError)
    [problem] = info.value.problems
    assert problem.startswith(f"{path}: " if not expected.startswith("line") else f"{path} line")
    assert expected in problem


def test_many_bad_rows_make_one_line_that_counts_the_rest(tmp_path):
    export_study(tmp_path, EVENTS, RUNS, ANSWERS)
    path = tmp_path / "sessions.csv"
    path.write_text(path.read_text(encoding="utf-8").replace(",4,0.0,0.0,\n", ",9,0.0,0.0,\n"), encoding="utf-8")
    with pytest.raises(StudyFileError) as info:
        read_study([path])
    assert info.value.problems == [f"{path} line 2, column seq: 9 is outside 1–7 (and 1 more bad row(s) in this file)"]


def test_unreadable_inputs_are_named(tmp_path):
    (tmp_path / "empty").mkdir()
    latin = tmp_path / "questionnaire.csv"
    latin.write_bytes("participant_id,condition,item,value\nP1,,gender,f\xe9minin\n".encode("latin-1"))
    stray = tmp_path / "notes.csv"
    stray.write_text("when,what\n1,2\n", encoding="utf-8")
    with pytest.raises(StudyFileError) as info:
        read_study([tmp_path / "missing", tmp_path / "empty"])
    assert info.value.problems == [f"{tmp_path / 'missing'}: no such file or folder",
                                   f"{tmp_path / 'empty'}: no events.csv, sessions.csv, questionnaire.csv "
                                   "in this folder or below"]
    with pytest.raises(StudyFileError) as info:
        read_study([latin, stray])
    assert info.value.problems[0] == f"{latin} line 2: not UTF-8 text (save it as UTF-8)"
    assert info.value.problems[1].startswith(f"{stray}: not a study file")


def test_a_spreadsheets_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "questionnaire.csv"
    path.write_bytes(b"\xef\xbb\xbfparticipant_id,condition,item,value\r\nP1,,age,30\r\n")
    assert read_study([path]).answers == [Answer("P1", "", "age", "30")]


def test_a_crash_mid_write_leaves_the_previous_file_and_no_temporary(tmp_path):
    path = write_csv(tmp_path / "events.csv", ("a", "b"), [("1", "2")])
    before = path.read_bytes()

    def rows_then_crash():
        yield ("3", "4")
        raise RuntimeError("power cut")

    with pytest.raises(RuntimeError, match="power cut"):
        write_csv(path, ("a", "b"), rows_then_crash())
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["events.csv"]


def test_exports_are_readable_by_others_not_private_temporaries(tmp_path):
    path = write_csv(tmp_path / "sessions.csv", ("a",), [])
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
