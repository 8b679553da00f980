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
