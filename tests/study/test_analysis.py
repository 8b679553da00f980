"""Study-level analysis: Table I, towers, SEQ and paired tests, on a tiny study worked out by
hand and on a generated 40-participant study; the `analyze` command's exits."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from scipy.stats import wilcoxon

from telesim_gui.cli import main
from telesim_gui.core.study.analysis import run_analysis
from telesim_gui.core.study.analysis.paired_tests import wilcoxon_pairs
from telesim_gui.core.study.analysis.synthetic import synthesize_study, write_synthetic_study
from telesim_gui.core.study.exports import StudyFileError, export_study, read_study
from telesim_gui.core.study.records import Answer, PhaseRun, StudyEvent

BAXTER, UR3 = "baxter_index", "ur3_senseglove"
FIGURES = ("towers_completion", "towers_time", "seq")
TABLES = ("summary.csv", "towers.csv", "tests.csv", "participants.csv")


def read_rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def num(text):
    return None if text == "" else float(text)


# ---- a tiny study, worked out by hand ------------------------------------------------------
#            picks places drops collapses  towers at (s)   SEQ
# P1 baxter    4     3      1      1        100, 250        5 (run)
# P2 baxter    2     2      0      0        200             4 (run)
# P3 baxter    4     2      2      2        -               6 (questionnaire only)
# P1 ur3       2     1      1      0        -               2 (run)
# P2 ur3       0     0      0      0        -               3 (run)      no picks: no rates
# P3 ur3       5     3      2      0        300             1 (questionnaire only)
TINY = {("P1", BAXTER): (4, 3, 1, 1, (100, 250), 5), ("P2", BAXTER): (2, 2, 0, 0, (200,), 4),
        ("P3", BAXTER): (4, 2, 2, 2, (), None), ("P1", UR3): (2, 1, 1, 0, (), 2),
        ("P2", UR3): (0, 0, 0, 0, (), 3), ("P3", UR3): (5, 3, 2, 0, (300,), None)}


def tiny_study():
    events, runs, ids = [], [], iter(range(1, 1000))
    for (pid, condition), (picks, places, drops, collapses, towers, seq) in TINY.items():
        def add(kind, t, source="manual", pid=pid, condition=condition):
            events.append(StudyEvent(next(ids), f"S-{pid}", pid, condition, "r", "c", "task", kind, t,
                                     "2024-05-06T10:00:00.000+02:00", source))
        add("phase_start", 0.0)
        for kind, n in (("pick", picks), ("place", places), ("drop", drops), ("collapse", collapses)):
            for i in range(n):
                add(kind, 10.0 + i)
        for t in towers:
            add("tower", float(t))
        if picks:
            add("pick", 5.0, "auto")  # the twin saw a pick too: the experimenter's log still wins
        runs.append(PhaseRun(f"S-{pid}", pid, condition, "r", "c", "task", 600.0, seq))
    answers = [Answer("P3", BAXTER, "seq", "6"), Answer("P3", UR3, "seq", "1"), Answer("P1", "", "age", "30")]
    return events, runs, answers


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    base = tmp_path_factory.mktemp("tiny")
    export_study(base / "in", *tiny_study())
    result = run_analysis([base / "in"], base / "out")
    return result, base / "out"


def test_the_summary_table_matches_the_hand_calculation(tiny):
    _, out = tiny
    table = {(r["condition"], r["metric"]): (int(r["n"]), *map(num, (r["min"], r["mean"], r["std"], r["max"])))
             for r in read_rows(out / "summary.csv")}
    expected = {
        (BAXTER, "placing_rate"): (3, 0.5, 0.75, 0.25, 1.0),
        (BAXTER, "dropping_rate"): (3, 0.0, 0.25, 0.25, 0.5),
        (BAXTER, "collapse_rate"): (3, 0.0, 4 / 9, math.sqrt(21 / 81), 1.0),
        (BAXTER, "still_in_place_rate"): (3, 0.0, 0.5, 0.5, 1.0),
        (BAXTER, "towers"): (3, 0.0, 1.0, 1.0, 2.0),
        (BAXTER, "seq"): (3, 4.0, 5.0, 1.0, 6.0),
        (UR3, "placing_rate"): (2, 0.5, 0.55, math.sqrt(0.005), 0.6),  # P2 never picked: left out
        (UR3, "dropping_rate"): (2, 0.4, 0.45, math.sqrt(0.005), 0.5),
        (UR3, "collapse_rate"): (2, 0.0, 0.0, 0.0, 0.0),
        (UR3, "still_in_place_rate"): (2, 0.5, 0.55, math.sqrt(0.005), 0.6),
        (UR3, "towers"): (3, 0.0, 1 / 3, math.sqrt(1 / 3), 1.0),
        (UR3, "seq"): (3, 1.0, 2.0, 1.0, 3.0),
    }
    assert set(table) == set(expected)
    for key, (n, *stats) in expected.items():
        assert table[key][0] == n, key
        assert table[key][1:] == pytest.approx(stats, abs=1e-9), key


def test_towers_table_counts_participants_reaching_each_tower(tiny):
    _, out = tiny
    rows = [(r["condition"], int(r["tower_index"]), int(r["n_participants"]), float(r["pct_participants"]),
             *map(num, (r["time_min_s"], r["time_q1_s"], r["time_median_s"], r["time_q3_s"], r["time_max_s"])))
            for r in read_rows(out / "towers.csv")]
    expected = [(BAXTER, 1, 2, 200 / 3, 100.0, 125.0, 150.0, 175.0, 200.0),  # P1, P2
                (BAXTER, 2, 1, 100 / 3, 150.0, 150.0, 150.0, 150.0, 150.0),  # P1's second took 150 s
                (UR3, 1, 1, 100 / 3, 300.0, 300.0, 300.0, 300.0, 300.0),
                (UR3, 2, 0, 0.0, None, None, None, None, None)]  # nobody: 0 %, no times
    assert [r[:3] for r in rows] == [e[:3] for e in expected]
    for row, want in zip(rows, expected, strict=True):
        assert row[3:] == pytest.approx(want[3:]), row


def test_paired_tests_use_the_participants_with_both_conditions(tiny):
    result, out = tiny
    tests = {r["metric"]: r for r in read_rows(out / "tests.csv")}
    placing = tests["placing_rate"]
    assert (placing["condition_a"], placing["condition_b"], placing["n"]) == (BAXTER, UR3, "2")
    expected = wilcoxon([0.75, 0.5], [0.5, 0.6])  # P1, P3; P2 has no UR3 placing rate
    assert float(placing["statistic"]) == pytest.approx(expected.statistic)
    assert float(placing["p_value"]) == pytest.approx(expected.pvalue)
    seq = tests["seq"]
    assert seq["n"] == "3"
    assert float(seq["p_value"]) == pytest.approx(wilcoxon([5, 4, 6], [2, 3, 1]).pvalue)
    collapse = tests["collapse_rate"]  # P1 1/3 vs 0, P3 1.0 vs 0
    assert collapse["n"] == "2" and collapse["test"].startswith("wilcoxon")
    assert [t.metric for t in result.tests] == list(tests)


def test_a_test_that_cannot_be_run_says_why_and_leaves_the_numbers_empty():
    assert wilcoxon_pairs([(0.5, 0.5), (0.2, 0.2), (1.0, 1.0)]) == (None, None, "not run: all differences are zero")
    assert wilcoxon_pairs([(0.5, 0.1)]) == (None, None, "not run: 1 paired participant(s), needs 2")
    assert wilcoxon_pairs([])[2] == "not run: 0 paired participant(s), needs 2"
    statistic, p, test = wilcoxon_pairs([(1, 1), (3, 1), (5, 2), (4, 0)])
    reference = wilcoxon([1, 3, 5, 4], [1, 1, 2, 0])
    assert (statistic, p) == pytest.approx((reference.statistic, reference.pvalue))
    assert test == "wilcoxon signed-rank, two-sided, 1 zero difference(s) dropped"


def test_the_source_choice_reaches_the_analysis(tmp_path):
    events, runs, answers = tiny_study()
    export_study(tmp_path / "in", events, runs, answers)
    manual = run_analysis([tmp_path / "in"], tmp_path / "manual", figures=False)
    auto = run_analysis([tmp_path / "in"], tmp_path / "auto", source="auto", figures=False)
    assert {s.task.source for s in manual.scores} == {"manual", "none"}  # P2 on the UR3 logged nothing
    assert {(s.task.picks, s.task.places, s.task.source) for s in auto.scores} == {(1, 0, "auto"), (0, 0, "none")}
    assert {r["source"] for r in read_rows(tmp_path / "auto" / "participants.csv")} == {"auto", "none"}


# ---- a generated 40-participant study ------------------------------------------------------

@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    base = tmp_path_factory.mktemp("generated")
    write_synthetic_study(base / "in", participants=40, seed=7)
    return run_analysis([base / "in"], base / "out"), base / "out"


def test_every_table_and_figure_is_written(generated):
    result, out = generated
    expected = {out / t for t in TABLES} | {out / f"{f}.{x}" for f in FIGURES for x in ("png", "svg")}
    assert set(result.written) == expected
    assert all(p.stat().st_size > 0 for p in expected)
    # How long it takes is printed by `analyze` (its summary line), not asserted: a loaded machine
    # is not a slower program.
    assert (len(result.participants), result.conditions) == (40, [BAXTER, UR3])


def test_figures_are_valid_png_and_svg(generated):
    _, out = generated
    for stem in FIGURES:
        png = (out / f"{stem}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
        width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
        assert width > 300 and height > 300
        root = ET.parse(out / f"{stem}.svg").getroot()
        assert root.tag == "{http://www.w3.org/2000/svg}svg"


def test_generated_tables_agree_with_the_per_participant_scores(generated):
    _, out = generated
    people = read_rows(out / "participants.csv")
    by = {(r["participant_id"], r["condition"]): r for r in people}
    for row in read_rows(out / "tests.csv"):
        pairs = [(num(by[(p, BAXTER)][row["metric"]]), num(by[(p, UR3)][row["metric"]]))
                 for p in sorted({r["participant_id"] for r in people})]
        pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
        assert int(row["n"]) == len(pairs)
        # Differences rounded as paired_tests does, so equal fractions tie whatever their float ulps.
        reference = wilcoxon([round(a - b, 9) for a, b in pairs])
        assert float(row["statistic"]) == pytest.approx(reference.statistic)
        assert float(row["p_value"]) == pytest.approx(reference.pvalue)
    for row in read_rows(out / "summary.csv"):
        values = [num(r[row["metric"]]) for r in people if r["condition"] == row["condition"]]
        values = [v for v in values if v is not None]
        mean = sum(values) / len(values)
        assert int(row["n"]) == len(values)
        assert float(row["mean"]) == pytest.approx(mean)
        assert float(row["std"]) == pytest.approx(math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1)))


def test_the_generated_study_looks_like_the_papers(generated):
    result, _ = generated
    means = {(r.condition, r.metric): r.mean for r in result.summary}
    assert 0.6 < means[(BAXTER, "placing_rate")] < 0.9 and 0.3 < means[(UR3, "placing_rate")] < 0.6
    assert means[(BAXTER, "seq")] > means[(UR3, "seq")]
    first = {r.condition: r.pct_participants for r in result.towers if r.tower_index == 1}
    assert 65 < first[BAXTER] <= 100 and 30 < first[UR3] < 75
    study = synthesize_study(40, seed=7)
    assert any(e.undone for e in study.events) and any(e.source == "auto" for e in study.events)
    assert synthesize_study(5, seed=3) == synthesize_study(5, seed=3)


def test_figures_are_byte_identical_between_runs(generated, tmp_path):
    _, out = generated
    again = run_analysis([out.parent / "in"], tmp_path)
    assert (tmp_path / "seq.svg").read_bytes() == (out / "seq.svg").read_bytes()
    assert again.summary == generated[0].summary


# ---- the command ---------------------------------------------------------------------------

def analyze(*argv: str) -> int:
    return main(["analyze", *argv])


def test_analyze_prints_what_it_wrote_and_how_long_it_took(generated, tmp_path, capsys):
    _, out = generated
    assert analyze(str(out.parent / "in"), "--out", str(tmp_path / "report"), "--source", "any") == 0
    printed = capsys.readouterr().out
    for name in TABLES:
        assert f"wrote {tmp_path / 'report' / name}\n" in printed
    assert "analyzed 40 participant(s) × 2 condition(s)" in printed and "source any" in printed
    assert "places / picks" in printed


def test_analyze_bad_input_exits_2_with_one_line_naming_the_file(tmp_path, capsys):
    export_study(tmp_path / "in", *tiny_study())
    events = tmp_path / "in" / "events.csv"
    events.write_text(events.read_text(encoding="utf-8").replace(",pick,10.0,", ",pick,ten,", 1), encoding="utf-8")
    assert analyze(str(tmp_path / "in"), "--out", str(tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(events) in err and "column t_s" in err
    assert "Traceback" not in err and not (tmp_path / "out").exists()

    assert analyze(str(tmp_path / "nowhere"), "--out", str(tmp_path / "out")) == 2
    assert capsys.readouterr().err == f"{tmp_path / 'nowhere'}: no such file or folder\n"


def test_analyze_refuses_a_study_without_a_task_phase_and_an_unwritable_out(tmp_path, capsys):
    export_study(tmp_path / "pre", [], [], [Answer("P1", "", "age", "30")])
    assert analyze(str(tmp_path / "pre"), "--out", str(tmp_path / "out")) == 2
    assert "no task phase to analyze" in capsys.readouterr().err
    export_study(tmp_path / "in", *tiny_study())
    (tmp_path / "taken").write_text("a file, not a folder")
    assert analyze(str(tmp_path / "in"), "--out", str(tmp_path / "taken")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "taken" in err and "cannot be written" in err


def test_read_study_errors_are_value_errors_for_callers_that_know_no_better(tmp_path):
    with pytest.raises(ValueError):
        read_study([tmp_path / "nothing here"])
    assert issubclass(StudyFileError, ValueError)


def test_importing_the_analysis_loads_neither_matplotlib_nor_scipy():
    probe = ("import sys, telesim_gui.core.study.analysis, telesim_gui.core.study.analysis.command\n"
             "print(sorted(m for m in ('matplotlib', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_without_events_csv_the_counts_of_sessions_csv_are_used_and_said_so(tmp_path):
    export_study(tmp_path / "in", *tiny_study())
    (tmp_path / "in" / "events.csv").unlink()
    result = run_analysis([tmp_path / "in"], tmp_path / "out", figures=False)
    placing = next(r for r in result.summary if (r.condition, r.metric) == (BAXTER, "placing_rate"))
    assert (placing.n, placing.mean) == (3, pytest.approx(0.75))
    assert {s.task.source for s in result.scores} == {"sessions.csv"}
    assert any("no rows in events.csv" in note for note in result.notes)
