"""The groups the Safety dock and the limits dialog both show, built once so the two read alike:
the safety planes (their table's columns and the Add plane button) and the workspace box (its
min/max × x, y, z grid). Each caller brings its own editors: the dock's go live at once, the
dialog's edit a draft that is saved."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QGridLayout,
    QGroupBox,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QVBoxLayout,
    QWidget,
)

PLANE_COLUMNS = ("On", "Name", "Point x", "Point y", "Point z", "Normal x", "Normal y", "Normal z",
                 "Slow band (m)", "")
AXES = "xyz"
ENDS = ("min", "max")


def set_up_plane_table(table: QTableWidget) -> None:
    """A plane table's columns: the check box and the Remove button narrow, the numbers wide."""
    table.setObjectName("plane-table")
    table.setColumnCount(len(PLANE_COLUMNS))
    table.setHorizontalHeaderLabels(list(PLANE_COLUMNS))
    header = table.horizontalHeader()
    header.setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
    for col in (0, len(PLANE_COLUMNS) - 1):
        header.setSectionResizeMode(col, QHeaderView.ResizeMode.ResizeToContents)
    table.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)


def planes_group(table: QTableWidget, add_plane: Callable[[], object]) -> QGroupBox:
    """The plane table under its title, with the Add plane button below it."""
    group = QGroupBox("Safety planes (the robot stays on the side the normal points to)")
    add = QPushButton("Add plane")
    add.setObjectName("add-plane")
    add.clicked.connect(add_plane)
    box = QVBoxLayout(group)
    box.addWidget(table)
    box.addWidget(add, 0, Qt.AlignmentFlag.AlignLeft)
    return group


def workspace_group(editor: Callable[[str, int], QWidget]) -> QGroupBox:
    """The workspace box as a grid: a row per end ("min", "max"), a column per axis; `editor(end,
    k)` makes the editor of corner `end`'s k-th coordinate."""
    group = QGroupBox("Workspace box the TCP stays in (m, robot base frame)")
    grid = QGridLayout(group)
    for col, axis in enumerate(AXES, start=1):
        grid.addWidget(QLabel(axis), 0, col, Qt.AlignmentFlag.AlignCenter)
    for row, end in enumerate(ENDS, start=1):
        grid.addWidget(QLabel(end), row, 0)
        for k in range(len(AXES)):
            grid.addWidget(editor(end, k), row, k + 1)
    return group
