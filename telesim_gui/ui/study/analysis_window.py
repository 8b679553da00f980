"""Analysis…: the study's exports in, the paper's tables and figures out (as `telesim-gui
analyze` writes them), shown here: the summary table (Table I), towers, paired tests and every
figure, with the rate formulas written beside them (the paper does not give its own).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, QThreadPool
from PySide6.QtGui import QPixmap
from PySide6.QtWidgets import (
    QComboBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.analysis.paired_tests import TEST_COLUMNS
from telesim_gui.core.study.analysis.run import AnalysisResult
from telesim_gui.core.study.analysis.summary import SUMMARY_COLUMNS
from telesim_gui.core.study.analysis.towers import TOWER_COLUMNS
from telesim_gui.core.study.metrics import FORMULAS_TEXT, RATES, SOURCE_CHOICES
from telesim_gui.ui.study.analysis_empty import empty_reasons, no_result_reasons
from telesim_gui.ui.study.analysis_job import AnalysisJob
from telesim_gui.ui.study.labels import ERROR_STYLE


def _number(x: float | None, percent: bool = False) -> str:
    if x is None:
        return ""
    return f"{100 * x:.2f} %" if percent else f"{x:.2f}"


def summary_cells(row) -> list[str]:
    """Rates as percentages, like the paper's Table I; the CSV keeps the fractions."""
    percent = row.metric in RATES
    return [row.condition, row.metric, str(row.n),
            *(_number(x, percent) for x in (row.min, row.mean, row.std, row.max))]


def fill_table(table: QTableWidget, columns, rows: list[list[str]]) -> None:
    table.clear()
    table.setColumnCount(len(columns))
    table.setHorizontalHeaderLabels(list(columns))
    table.setRowCount(len(rows))
    for r, cells in enumerate(rows):
        for c, text in enumerate(cells):
            item = QTableWidgetItem(text)
            item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
            table.setItem(r, c, item)
    table.resizeColumnsToContents()


class FigureLabel(QLabel):
    """A figure scaled to the space it has, proportions kept (the PNGs are drawn for print)."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.figure = QPixmap()
        self.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setMinimumSize(200, 150)

    def show_figure(self, path: Path) -> None:
        self.figure = QPixmap(str(path))
        self._fit()

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._fit()

    def _fit(self) -> None:
        if not self.figure.isNull():
            self.setPixmap(self.figure.scaled(self.size(), Qt.AspectRatioMode.KeepAspectRatio,
                                              Qt.TransformationMode.SmoothTransformation))


REASON_STYLE = "color: #7a4b00; font-style: italic;"  # a note, not an error: the run worked


class AnalysisWindow(QWidget):
    def __init__(self, inputs: Path, out_dir: Path, parent: QWidget | None = None):
        super().__init__(parent, Qt.WindowType.Window)
        self.setObjectName("analysis-window")
        self.setWindowTitle("Study analysis")
        self.pool = QThreadPool(self)
        self.job: AnalysisJob | None = None
        self.result: AnalysisResult | None = None
        self.inputs_edit = QLineEdit(str(inputs))
        self.out_edit = QLineEdit(str(out_dir))
        self.source_box = QComboBox()
        self.source_box.addItems(list(SOURCE_CHOICES))
        self.source_box.setToolTip("manual: the experimenter's events where a phase has any, the twin's otherwise")
        self.run_button = QPushButton("Run analysis")
        self.run_button.clicked.connect(self.run)
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.summary_table, self.towers_table, self.tests_table = QTableWidget(), QTableWidget(), QTableWidget()
        self.summary_table.setObjectName("summary-table")
        self.notes = QLabel()
        self.notes.setWordWrap(True)
        self.reason_labels: dict[str, QLabel] = {}  # tab key → why it is empty (analysis_empty.py)
        self.tabs = QTabWidget()
        self.tabs.addTab(self._with_reason("summary", self.summary_table, self.notes), "Summary")
        self.tabs.addTab(self._with_reason("towers", self.towers_table), "Towers")
        self.tabs.addTab(self._with_reason("tests", self.tests_table), "Paired tests")
        self.figure_tabs: dict[str, FigureLabel] = {}
        self.formulas = QLabel(f"<b>How the metrics are computed.</b> {FORMULAS_TEXT}")
        self.formulas.setObjectName("formulas")
        self.formulas.setWordWrap(True)
        form = QFormLayout()
        form.addRow("Study files", self.inputs_edit)
        form.addRow("Write results to", self.out_edit)
        row = QHBoxLayout()
        row.addWidget(QLabel("Events counted"))
        row.addWidget(self.source_box)
        row.addStretch(1)
        row.addWidget(self.run_button)
        column = QVBoxLayout(self)
        column.addLayout(form)
        column.addLayout(row)
        column.addWidget(self.status)
        column.addWidget(self.tabs, 1)
        column.addWidget(self.formulas)
        self.resize(900, 700)

    def _with_reason(self, key: str, content: QWidget, *below: QWidget) -> QWidget:
        """A tab: the line saying why it is empty (hidden when it is not), then its content."""
        reason = QLabel()
        reason.setObjectName(f"empty-{key}")
        reason.setWordWrap(True)
        reason.setStyleSheet(REASON_STYLE)
        reason.hide()
        self.reason_labels[key] = reason
        tab = QWidget()
        column = QVBoxLayout(tab)
        column.addWidget(reason)
        column.addWidget(content, 1)
        for widget in below:
            column.addWidget(widget)
        return tab

    def show_reasons(self, reasons: dict[str, str]) -> None:
        for key, label in self.reason_labels.items():
            label.setText(reasons.get(key, ""))
            label.setVisible(bool(reasons.get(key)))

    def run(self) -> None:
        inputs = [Path(p.strip()) for p in self.inputs_edit.text().split(";") if p.strip()]
        self.run_button.setEnabled(False)
        self.status.setStyleSheet("")
        self.status.setText("Analysing…")
        self.job = AnalysisJob(inputs, Path(self.out_edit.text().strip()), self.source_box.currentText(), self)
        self.job.finished.connect(self.show_result)
        self.job.failed.connect(self.show_failure)
        self.job.start(self.pool)

    def show_failure(self, text: str) -> None:
        self.run_button.setEnabled(True)
        self.status.setStyleSheet(ERROR_STYLE)
        self.status.setText(text)
        self.show_reasons(no_result_reasons(text.splitlines()[0] if text else "the analysis failed"))

    def show_result(self, result: AnalysisResult) -> None:
        self.result = result
        self.run_button.setEnabled(True)
        self.status.setText(f"{len(result.participants)} participants, {len(result.conditions)} conditions: "
                            f"{len(result.written)} files written to {result.out_dir} ({result.elapsed_s:.1f} s)")
        fill_table(self.summary_table, SUMMARY_COLUMNS, [summary_cells(r) for r in result.summary])
        fill_table(self.towers_table, TOWER_COLUMNS, [r.cells() for r in result.towers])
        fill_table(self.tests_table, TEST_COLUMNS, [r.cells() for r in result.tests])
        self.notes.setText("\n".join(result.notes))
        for path in (p for p in result.written if p.suffix == ".png"):
            self._show_figure(path)
        self.show_reasons(empty_reasons(result))

    def _show_figure(self, path: Path) -> None:
        label = self.figure_tabs.get(path.stem)
        if label is None:
            label = self.figure_tabs[path.stem] = FigureLabel()
            self.tabs.addTab(self._with_reason(path.stem, label), path.stem.replace("_", " "))
        label.show_figure(path)

    def closeEvent(self, event) -> None:
        self.pool.waitForDone()  # a run in progress finishes writing its files
        super().closeEvent(event)
