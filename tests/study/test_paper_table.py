"""A study beside the paper's Table I (core/study/analysis/paper_table.py) and `telesim-gui
calibrate`: worked out by hand on a few participants, and run on a written study."""

from __future__ import annotations

import csv

import pytest

from telesim_gui.cli import main
from telesim_gui.core.study.analysis.paper_table import (
    PAPER_TABLE_I,
    TOWER_SHARE,
    format_paper_table,
    paper_rows,
)
from telesim_gui.core.study.analysis.scores import ParticipantScores
from telesim_gui.core.study.analysis.synthetic import write_synthetic_study
from telesim_gui.core.study.metrics import PhaseMetrics


def _score(pid, condition, robot, picks, places, drops, collapses, towers, assistance=""):
    task = PhaseMetrics(f"S-{pid}", pid, condition, robot, "autopilot", "task", picks, places, drops, collapses,
                        towers, assistance=assistance)
    return ParticipantScores(pid, condition, task)


#            picks places drops collapses towers   placing  dropping  collapse
# P1 ur3       10     5     5      1        1        50 %     50 %     20 %
# P2 ur3       10     2     8      0        0        20 %     80 %      0 %
# P3 ur3        4     4     0      2        1       100 %      0 %     50 %
# P4 ur3        0     0     0      0        0          —        —        —   (no picks: no rates)
UR3 = [_score("P1", "ur3", "ur3_t42", 10, 5, 5, 1, 1), _score("P2", "ur3", "ur3_t42", 10, 2, 8, 0, 0),
       _score("P3", "ur3", "ur3_t42", 4, 4, 0, 2, 1), _score("P4", "ur3", "ur3_t42", 0, 0, 0, 0, 0)]


def _row(rows, metric):
    return next(r for r in rows if r.metric == metric)


def test_each_rate_beside_the_paper_s_within_one_of_its_sd():
    rows, notes = paper_rows(UR3)
    assert notes == [] and [r.metric for r in rows] == [*PAPER_TABLE_I["ur3_t42"], TOWER_SHARE]
    placing = _row(rows, "placing_rate")
    assert placing.n == 3 and placing.mean == pytest.approx(170 / 3)
    assert placing.std == pytest.approx(40.414518843, abs=1e-6)  # sample sd of 50, 20, 100
    assert (placing.paper_mean, placing.paper_std) == (46.29, 17.97)
    assert placing.within  # 56.7 is 10.4 from 46.29: inside 17.97
    dropping = _row(rows, "dropping_rate")
    assert dropping.mean == pytest.approx(130 / 3) and dropping.within  # 43.3 against 53.37 ± 18.63
    collapse = _row(rows, "collapse_rate")
    assert collapse.mean == pytest.approx((20 + 0 + 50) / 3) and collapse.within is True
    still = _row(rows, "still_in_place_rate")  # (5-1)/10, 2/10, (4-2)/4: 40, 20, 50 → 36.7 vs 46.93 ± 16.75
    assert still.mean == pytest.approx(110 / 3) and still.within
    towers = _row(rows, TOWER_SHARE)  # 2 of the 4 participants built one: all of them count, not only pickers
    assert (towers.n, towers.mean, towers.std, towers.paper_mean, towers.tolerance) == (4, 50.0, None, 50.0, 15.0)
    assert towers.within


def test_outside_the_target_says_no_and_the_tower_share_has_its_own_tolerance():
    clumsy = [_score(f"P{k}", "ur3", "ur3_t42", 10, 1, 9, 1, 0) for k in range(5)]
    rows, _ = paper_rows(clumsy)
    assert _row(rows, "dropping_rate").mean == pytest.approx(90.0) and _row(rows, "dropping_rate").within is False
    assert _row(rows, TOWER_SHARE).mean == 0.0 and _row(rows, TOWER_SHARE).within is False  # 0 against 50 ± 15
    assert _row(rows, "placing_rate").std == 0.0
    edge = [_score("P1", "b", "baxter", 10, 9, 1, 0, 1)] * 6 + [_score("P7", "b", "baxter", 10, 9, 1, 0, 0)]
    rows, _ = paper_rows(edge)
    assert _row(rows, TOWER_SHARE).mean == pytest.approx(600 / 7) and _row(rows, TOWER_SHARE).within  # 85.7 vs 85


def test_conditions_the_paper_has_no_row_for_are_named_not_compared():
    others = [*UR3, _score("P1", "ur3 blend", "ur3_t42", 5, 5, 0, 0, 1, assistance="blend"),
              _score("P1", "panda", "franka_panda", 5, 5, 0, 0, 1)]
    rows, notes = paper_rows(others)
    assert {r.condition for r in rows} == {"ur3"}
    assert notes == ["panda: not compared (robot franka_panda)",
                     "ur3 blend: not compared (assistance blend: the paper's people had direct control)"]
    text = format_paper_table(rows)
    assert text.splitlines()[0] == "ur3 (ur3_t42), against the paper's 37 participants"
    lines = {line[:16].strip(): line[16:].split() for line in text.splitlines()[2:]}
    assert lines["dropping"] == ["3", "43.3", "±", "40.4", "%", "53.4", "±", "18.6", "%", "yes", "(1", "sd)"]
    assert lines[">= 1 tower"] == ["4", "50.0", "%", "50.0", "%", "yes", "(±15", "pts)"]


def test_the_calibrate_command_prints_the_table_and_writes_it(tmp_path, capsys):
    write_synthetic_study(tmp_path / "study", 12, 3)
    out_csv = tmp_path / "paper.csv"
    assert main(["calibrate", str(tmp_path / "study"), "--csv", str(out_csv)]) == 0
    printed = capsys.readouterr().out
    assert "baxter_index (baxter), against the paper's 37 participants" in printed
    assert "ur3_senseglove (ur3_t42)" in printed and "within the target: " in printed
    with open(out_csv, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 10 and {r["within"] for r in rows} <= {"yes", "no"}
    assert rows[0]["metric"] == "placing_rate" and float(rows[0]["paper_mean_pct"]) == 77.42


def test_the_calibrate_command_says_what_is_wrong_with_its_input(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and "Traceback" not in err
    write_synthetic_study(tmp_path / "study", 4, 0)
    assert main(["calibrate", str(tmp_path / "study"), "--csv", str(tmp_path / "study")]) == 2  # a folder
    err = capsys.readouterr().err
    assert err.startswith(f"{tmp_path / 'study'}: cannot be written") and "Traceback" not in err
