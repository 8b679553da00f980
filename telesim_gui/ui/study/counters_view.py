"""The phase's counts per event, the experimenter's beside the twin's, with the rows where they
disagree marked: a miscount is easiest to fix while the participant is still at it."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QHeaderView,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.metrics import FORMULAS_TEXT
from telesim_gui.core.study.records import TASK_EVENTS
from telesim_gui.core.study.session import LOGGABLE, StudySession

DISAGREE = QColor("#ffd7a8")


def disagreements(manual: dict[str, int], auto: dict[str, int]) -> list[str]:
    """'place 3 / 2' for each task event the two sources counted differently."""
    return [f"{kind} {manual[kind]} / {auto[kind]}" for kind in TASK_EVENTS if manual[kind] != auto[kind]]


class CountersView(QWidget):
    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.table = QTableWidget(len(LOGGABLE), 2)
        self.table.setObjectName("counters")
        self.table.setHorizontalHeaderLabels(["Experimenter", "Twin"])
        self.table.setVerticalHeaderLabels(list(LOGGABLE))
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # the keys belong to the study, not the table
        self.table.setToolTip(FORMULAS_TEXT)  # how these counts become the study's rates
        rows = self.table.verticalHeader()
        rows.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        rows.setDefaultSectionSize(self.fontMetrics().height() + 8)
        # Every row in sight at once: a scrolled-away count is a miscount nobody sees.
        self.table.setFixedHeight(rows.defaultSectionSize() * len(LOGGABLE)
                                  + self.table.horizontalHeader().sizeHint().height() + 2 * self.table.frameWidth())
        self.table.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.verdict = QLabel()
        self.verdict.setObjectName("disagreement")
        self.verdict.setWordWrap(True)
        column = QVBoxLayout(self)
        column.setContentsMargins(0, 0, 0, 0)
        column.addWidget(self.table)
        column.addWidget(self.verdict)

    def cell(self, kind: str, source: str) -> str:
        return self.table.item(LOGGABLE.index(kind), 0 if source == "manual" else 1).text()

    def show_counts(self, s: StudySession | None, detecting: bool) -> None:
        """`detecting`: the twin watches this phase (a simulated robot), so its column counts."""
        manual = s.counts("manual") if s else dict.fromkeys(LOGGABLE, 0)
        auto = s.counts("auto") if s else dict.fromkeys(LOGGABLE, 0)
        compared = detecting or any(auto.values())  # a real robot: the twin's zeros mean nothing
        differ = disagreements(manual, auto) if compared else []
        for row, kind in enumerate(LOGGABLE):
            twin = str(auto[kind]) if kind in TASK_EVENTS and compared else "—"
            marked = compared and kind in TASK_EVENTS and manual[kind] != auto[kind]
            for col, text in enumerate((str(manual[kind]), twin)):
                item = QTableWidgetItem(text)
                item.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
                if marked:
                    item.setBackground(QBrush(DISAGREE))
                self.table.setItem(row, col, item)
        if s is None or not s.phase_events:
            self.verdict.setText("")
        elif differ:
            self.verdict.setText("Experimenter / twin disagree: " + ", ".join(differ))
        else:
            self.verdict.setText("Experimenter and twin agree." if compared else
                                 "The twin detects nothing here (real robot): only your log counts.")
