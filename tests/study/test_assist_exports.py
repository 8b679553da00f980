"""The twin's help in the study files (issue 17): sessions.csv times it per phase from the
assist_start / assist_end marks and names the condition's mode; the analysis summarises and
pairs conditions that differ only in their mode, and draws towers by mode."""

from __future__ import annotations

import csv

import pytest

from telesim_gui.core.study.analysis import run_analysis
from telesim_gui.core.study.export_journal import assistance_modes
from telesim_gui.core.study.exports import (
    ASSIST_COLUMNS,
    SESSION_EXPORT_COLUMNS,
    export_study,
    read_study,
)
from telesim_gui.core.study.metrics import assisted_seconds, phase_metrics
from telesim_gui.core.study.records import SESSION_COLUMNS, PhaseRun, StudyEvent

WALL = "2026-12-17T10:00:00.000+00:00"


def events_of(session, pid, condition, marks, duration=100.0, towers=()):
    """A task phase: its start and end, the given (kind, t) marks (source auto), and towers."""
    rows = [("phase_start", 0.0, "manual", ""), *((k, t, "auto", "front") for k, t in marks),
            *(("tower", t, "auto", "") for t in towers), ("phase_end", duration, "manual", "")]
    return [StudyEvent(i + 1, session, pid, condition, "ur3_t42", "c", "task", kind, t, WALL, source, cube)
            for i, (kind, t, source, cube) in enumerate(rows)]


def read_rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def test_assisted_time_pairs_each_start_with_the_end_after_it_and_an_open_start_runs_to_the_phase_end():
    marks = [("assist_start", 10.0), ("assist_end", 13.5), ("assist_end", 20.0),  # an end without a start: nothing
             ("assist_start", 30.0), ("assist_start", 31.0), ("assist_end", 32.0),  # a second start does not restart
             ("assist_start", 95.0)]  # never ended: runs to the phase's end at 100 s
    events = events_of("S1", "P01", "UR3 assisted", marks)
    assert assisted_seconds(events, 100.0) == pytest.approx(3.5 + 2.0 + 5.0)
    [row] = phase_metrics(events, [PhaseRun("S1", "P01", "UR3 assisted", "ur3_t42", "c", "task", 100.0)],
                          source="auto", modes={("S1", "UR3 assisted"): "assisted_grasp"})
    assert row.assisted_s == pytest.approx(10.5) and row.assisted_share == pytest.approx(0.105)
    assert row.assistance == "assisted_grasp"
    # The marks are not task events: they count as no pick, place or tower.
    assert (row.picks, row.places, row.towers) == (0, 0, 0)


def test_sessions_csv_adds_the_assist_columns_after_every_old_one_and_reads_them_back(tmp_path):
    events = events_of("S1", "P01", "UR3 assisted", [("assist_start", 10.0), ("assist_end", 14.0)])
    runs = [PhaseRun("S1", "P01", "UR3 assisted", "ur3_t42", "c", "task", 80.0)]
    export_study(tmp_path, events, runs, [], source="auto", modes={("S1", "UR3 assisted"): "assisted_grasp"})
    with open(tmp_path / "sessions.csv", encoding="utf-8", newline="") as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == SESSION_EXPORT_COLUMNS
    assert tuple(header[:len(SESSION_COLUMNS)]) == SESSION_COLUMNS  # every old column, in its old place
    assert tuple(header[len(SESSION_COLUMNS):]) == ASSIST_COLUMNS == ("assisted_s", "assisted_share", "assistance")
    [row] = read_rows(tmp_path / "sessions.csv")
    assert (row["assisted_s"], row["assisted_share"], row["assistance"]) == ("4.0", "0.05", "assisted_grasp")
    # events.csv keeps the marks, source auto, the goal as the cube.
    marks = [r for r in read_rows(tmp_path / "events.csv") if r["event"].startswith("assist_")]
    assert [(r["event"], r["source"], r["cube"]) for r in marks] == [("assist_start", "auto", "front"),
                                                                      ("assist_end", "auto", "front")]
    [back] = read_study([tmp_path / "sessions.csv"]).sessions
    assert (back.assistance, back.assisted_s, back.assisted_share) == ("assisted_grasp", 4.0, 0.05)


def test_a_sessions_csv_written_before_the_assist_columns_still_reads(tmp_path):
    path = tmp_path / "sessions.csv"
    with open(path, "w", encoding="utf-8", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(SESSION_COLUMNS)
        writer.writerow(["S1", "P01", "UR3", "ur3_t42", "c", "task", "600", "4", "3", "1", "0", "1", "0.75",
                         "0.25", "0.0", "0.75", "300", ""])
    [row] = read_study([path]).sessions
    assert (row.assistance, row.assisted_s, row.assisted_share, row.towers) == ("", None, None, 1)


def test_the_mode_comes_from_the_protocol_each_session_was_run_with():
    class Record:
        def __init__(self, session_id, protocol_json):
            self.session_id, self.protocol_json = session_id, protocol_json

    protocol = ('{"conditions": [{"name": "UR3", "assistance": {"mode": "direct"}}, '
                '{"name": "UR3 blend", "assistance": {"mode": "blend", "max_blend": 0.6}}, {"name": "old"}]}')
    assert assistance_modes([Record("S1", protocol), Record("S2", "not json")]) == {
        ("S1", "UR3"): "direct", ("S1", "UR3 blend"): "blend", ("S1", "old"): "direct"}


def _study(tmp_path, towers_direct, towers_assisted):
    """Participants P01… in a direct and an assisted condition of one robot (each a folder)."""
    for condition, mode, towers in (("UR3", "direct", towers_direct), ("UR3, assisted_grasp", "assisted_grasp",
                                                                        towers_assisted)):
        events, runs, modes = [], [], {}
        for n, count in enumerate(towers, start=1):
            session, pid = f"S-{mode}-{n}", f"P{n:02d}"
            marks = [("assist_start", 5.0 + 20 * k) for k in range(count)] if mode != "direct" else []
            marks = [m for start in marks for m in (start, ("assist_end", start[1] + 3.0))]
            events += events_of(session, pid, condition, marks, 600.0, towers=[100.0 * (k + 1) for k in range(count)])
            runs.append(PhaseRun(session, pid, condition, "ur3_t42", "c", "task", 600.0))
            modes[(session, condition)] = mode
        export_study(tmp_path / mode, events, runs, [], source="auto", modes=modes)


def test_analysis_pairs_conditions_that_differ_only_in_mode_and_draws_towers_by_mode(tmp_path):
    _study(tmp_path, towers_direct=[1, 0, 1, 2, 1], towers_assisted=[2, 2, 3, 3, 2])
    result = run_analysis([tmp_path / "direct", tmp_path / "assisted_grasp"], tmp_path / "out", "auto")
    assert result.conditions == ["UR3", "UR3, assisted_grasp"]
    tests = {t.metric: t for t in result.tests}
    assert tests["towers"].pairs == ((1.0, 2.0), (0.0, 2.0), (1.0, 3.0), (2.0, 3.0), (1.0, 2.0))
    share = tests["assisted_share"]
    assert share.n == 5 and all(a == 0.0 and b > 0.0 for a, b in share.pairs)
    summary = {(r.condition, r.metric): r for r in result.summary}
    assert summary[("UR3", "assisted_share")].mean == 0.0
    assert summary[("UR3, assisted_grasp", "assisted_share")].mean == pytest.approx(3.0 * 2.4 / 600.0)
    people = read_rows(tmp_path / "out" / "participants.csv")
    assert {(r["condition"], r["assistance"]) for r in people} == {("UR3", "direct"),
                                                                   ("UR3, assisted_grasp", "assisted_grasp")}
    for suffix in ("png", "svg"):
        assert (tmp_path / "out" / f"towers_by_mode.{suffix}").stat().st_size > 1000


def test_towers_by_mode_groups_each_robots_phases_by_their_mode(tmp_path):
    from telesim_gui.core.study.analysis.scores import participant_scores
    from telesim_gui.core.study.analysis.towers_by_mode import towers_by_mode

    _study(tmp_path, towers_direct=[1, 0], towers_assisted=[2, 3])
    scores = participant_scores(read_study([tmp_path]), "auto")
    assert towers_by_mode(scores) == {"ur3_t42": {"direct": [1, 0], "assisted_grasp": [2, 3]}}
