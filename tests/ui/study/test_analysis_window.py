"""The analysis window on a synthetic study: the summary table (rates as percentages), towers,
paired tests, every figure, and the metric formulas shown; unreadable input is a message."""

from __future__ import annotations

from telesim_gui.core.study.analysis.synthetic import write_synthetic_study
from telesim_gui.core.study.metrics import FORMULAS_TEXT, RATES
from telesim_gui.ui.study.analysis_window import AnalysisWindow

from .conftest import begin


def test_a_synthetic_study_fills_the_tables_and_figures(qtbot, tmp_path):
    write_synthetic_study(tmp_path / "exports", participants=8, seed=3)
    window = AnalysisWindow(tmp_path / "exports", tmp_path / "analysis")
    qtbot.addWidget(window)
    window.show()
    window.run()
    qtbot.waitUntil(lambda: window.result is not None, timeout=30_000)
    table = window.summary_table
    conditions = window.result.conditions
    assert len(conditions) == 2
    assert table.rowCount() == len(window.result.summary) >= 2 * len(RATES)
    assert [table.horizontalHeaderItem(c).text() for c in range(table.columnCount())] == [
        "condition", "metric", "n", "min", "mean", "std", "max"]
    placing = next(r for r in range(table.rowCount()) if table.item(r, 1).text() == "placing_rate")
    assert table.item(placing, 2).text() == "8" and table.item(placing, 4).text().endswith(" %")
    assert window.towers_table.rowCount() > 0 and window.tests_table.rowCount() > 0
    assert set(window.figure_tabs) == {"towers_completion", "towers_time", "seq"}
    assert all(not label.figure.isNull() for label in window.figure_tabs.values())
    assert FORMULAS_TEXT in window.formulas.text()
    assert (tmp_path / "analysis" / "summary.csv").is_file()
    window.close()


def test_a_study_without_a_task_phase_says_so(qtbot, tmp_path):
    (tmp_path / "empty").mkdir()
    window = AnalysisWindow(tmp_path / "empty", tmp_path / "analysis")
    qtbot.addWidget(window)
    window.run()
    qtbot.waitUntil(lambda: window.run_button.isEnabled(), timeout=30_000)
    assert window.result is None and window.status.text()
    assert window.summary_table.rowCount() == 0
    window.close()


def test_the_panels_analysis_button_exports_then_analyses_the_study(qtbot, panel, mode, clock):
    session = begin(mode)
    session.skip()
    panel.start()
    panel.log("pick")
    panel.log("place")
    clock.advance(121)
    panel.tick()
    window = panel.setup.open_analysis()
    assert (mode.folder / "exports" / "events.csv").is_file()
    qtbot.waitUntil(lambda: window.result is not None or window.run_button.isEnabled(), timeout=30_000)
    assert window.result is not None, window.status.text()
    assert window.result.participants == ["P01"]
    assert window.summary_table.rowCount() > 0
    window.close()


def _reason(window, key):
    label = window.reason_labels[key]
    return label.text() if not label.isHidden() else ""  # shown, on its tab (which may not be the current one)


def _analysed(qtbot, window):
    qtbot.waitUntil(lambda: window.result is not None or window.run_button.isEnabled(), timeout=30_000)
    assert window.result is not None, window.status.text()
    return window.result


def _task(panel, clock, kinds=("pick", "place")):
    panel.start()  # the task phase (training skipped)
    for kind in kinds:
        clock.advance(3)
        panel.log(kind)
    clock.advance(121)
    panel.tick()


def test_one_condition_only_says_why_there_is_no_paired_test(qtbot, panel, mode, clock):
    session = begin(mode)
    session.skip()
    _task(panel, clock)
    panel.setup.end_session_now()  # before the questionnaire and condition B
    window = panel.setup.open_analysis()
    qtbot.addWidget(window)
    window.show()
    result = _analysed(qtbot, window)
    assert result.conditions == ["A"] and window.tests_table.rowCount() == 0
    tests = _reason(window, "tests")
    assert "all in one condition (A)" in tests and "at least 2 participants" in tests and "6 before" in tests
    towers = _reason(window, "towers")
    assert window.towers_table.rowCount() == 0
    assert "No tower was built" in towers and "Events counted: manual" in towers
    assert "No tower was built" in _reason(window, "towers_completion") == towers
    assert "No SEQ answer" in _reason(window, "seq")
    assert "seq" in _reason(window, "summary")  # the one metric with no value at all
    window.close()


def test_one_participant_in_both_conditions_says_how_many_pairs_a_test_needs(qtbot, panel, mode, clock):
    session = begin(mode)
    for _ in session.conditions:
        session.skip()
        _task(panel, clock, ("pick", "place", "tower"))
        panel.questionnaire_dialog.form.fields["seq"].buttons[5].click()
        panel.questionnaire_dialog.submit_button.click()
    window = panel.setup.open_analysis()
    qtbot.addWidget(window)
    result = _analysed(qtbot, window)
    assert result.conditions == ["A", "B"] and window.tests_table.rowCount() == len(result.tests) > 0
    tests = _reason(window, "tests")
    assert f"{len(result.tests)} of {len(result.tests)} tests were not run" in tests
    assert "1 paired participant(s), needs 2" in tests and "at least 2 participants" in tests
    assert _reason(window, "towers") == "" and _reason(window, "seq") == ""  # those tabs show all they could
    window.close()


def test_a_big_enough_study_shows_no_reason_and_a_failed_run_says_why_on_every_tab(qtbot, tmp_path):
    write_synthetic_study(tmp_path / "exports", participants=8, seed=3)
    window = AnalysisWindow(tmp_path / "exports", tmp_path / "analysis")
    qtbot.addWidget(window)
    window.run()
    result = _analysed(qtbot, window)
    assert all(t.n >= 6 for t in result.tests if t.statistic is not None)
    assert _reason(window, "towers") == "" and _reason(window, "towers_time") == "" and _reason(window, "seq") == ""
    window.inputs_edit.setText(str(tmp_path / "nowhere"))
    window.run()
    qtbot.waitUntil(lambda: window.status.styleSheet() != "" and window.run_button.isEnabled(), timeout=30_000)
    for key in ("summary", "towers", "tests", "seq"):
        assert _reason(window, key).startswith("Nothing to show: "), key
    window.close()
