"""The safety planes as a table, one row per plane, every cell an editor bound to LimitsModel."""

from __future__ import annotations

import math

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractScrollArea,
    QCheckBox,
    QHeaderView,
    QLineEdit,
    QTableWidget,
    QToolButton,
    QWidget,
)

from telesim_gui.core.config.safety import SafetyPlane
from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.ui.panels.limits_groups import PLANE_COLUMNS, set_up_plane_table
from telesim_gui.ui.panels.widgets import CellNumberBox, show_checked, show_text, show_value

ENABLED, NAME, POINT, NORMAL, SLOW_BAND, REMOVE = 0, 1, 2, 5, 8, 9
ROWS_SHOWN = 3  # rows the table is always tall enough for: an added plane must not be hidden
NAME_SAMPLE = "plane 10"


def unit(vector) -> tuple[float, float, float]:
    """Scaled to length 1 when it has a length, else unchanged (the schema then says why).

    A normal is edited one component at a time and every edit goes live, so each intermediate
    vector must already be a unit one: typing y = 1 into (0, 0, 1) tilts the plane to 45°.
    """
    length = math.sqrt(sum(c * c for c in vector))
    return tuple(vector) if length < 1e-9 else tuple(c / length for c in vector)


class PlaneTable(QTableWidget):
    def __init__(self, limits: LimitsModel, parent: QWidget | None = None):
        super().__init__(0, len(PLANE_COLUMNS), parent)
        self.limits = limits
        set_up_plane_table(self)
        self._fit_columns()
        self.refresh()

    def _fit_columns(self) -> None:
        """Every header whole ("Point x", not "oint :"): columns as wide as their header or their
        editor, whichever is wider, and the table scrolls sideways when the dock is narrower."""
        header = self.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        # A name as wide as a short one, not as a line edit likes; a longer one is in its tooltip.
        header.setSectionResizeMode(NAME, QHeaderView.ResizeMode.Fixed)
        header.resizeSection(NAME, self.fontMetrics().horizontalAdvance(NAME_SAMPLE) + 16)
        header.setStretchLastSection(False)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
        self.setSizeAdjustPolicy(QAbstractScrollArea.SizeAdjustPolicy.AdjustIgnored)

    def _fit_height(self) -> None:
        """Tall enough for ROWS_SHOWN rows (or all of them, if fewer), the header and the
        sideways scroll bar."""
        row = self.rowHeight(0) if self.rowCount() else self.verticalHeader().defaultSectionSize()
        height = (self.horizontalHeader().sizeHint().height() + row * max(ROWS_SHOWN, min(self.rowCount(), 4))
                  + self.horizontalScrollBar().sizeHint().height() + 2 * self.frameWidth())
        self.setMinimumHeight(height)

    def cell(self, row: int, col: int, k: int = 0) -> QWidget:
        """The editor of one field: col is a column constant, k the axis within point/normal."""
        return self.cellWidget(row, col + k)

    def refresh(self) -> None:
        planes = self.limits.profile.safety.planes
        if self.rowCount() != len(planes):
            self._rebuild(len(planes))  # rows shift after an add or remove: rebind every editor
        for row, plane in enumerate(planes):
            self._show(row, plane)

    def _rebuild(self, rows: int) -> None:
        self.setRowCount(0)  # deletes the old editors, and their bound indices with them
        self.setRowCount(rows)
        for row in range(rows):
            enabled = QCheckBox()
            enabled.setObjectName(f"plane-{row}-enabled")
            enabled.toggled.connect(lambda on, row=row: self._current(row) and self.limits.set_plane_enabled(row, on))
            self.setCellWidget(row, ENABLED, enabled)
            name = QLineEdit()
            name.setObjectName(f"plane-{row}-name")
            name.editingFinished.connect(lambda row=row, name=name: self._rename(row, name.text()))
            self.setCellWidget(row, NAME, name)
            for key, col in (("point", POINT), ("normal", NORMAL)):
                for k in range(3):
                    box = CellNumberBox()
                    box.setObjectName(f"plane-{row}-{key}-{'xyz'[k]}")
                    box.valueChanged.connect(lambda v, row=row, key=key, k=k: self._set_axis(row, key, k, v))
                    self.setCellWidget(row, col + k, box)
            band = CellNumberBox(lo=-1.0, hi=10.0)
            band.setObjectName(f"plane-{row}-slow-band")
            band.valueChanged.connect(lambda v, row=row: self._current(row) and self.limits.update_plane(row, slow_band=v))
            self.setCellWidget(row, SLOW_BAND, band)
            remove = QToolButton()
            remove.setText("Remove")
            remove.setObjectName(f"plane-{row}-remove")
            remove.clicked.connect(lambda _=False, row=row: self._remove(row))
            self.setCellWidget(row, REMOVE, remove)
        self.resizeRowsToContents()
        self._fit_height()

    def _show(self, row: int, plane: SafetyPlane) -> None:
        show_checked(self.cell(row, ENABLED), plane.enabled)
        name = self.cell(row, NAME)
        show_text(name, plane.name)
        name.setToolTip(plane.name)
        if not name.hasFocus():
            name.setCursorPosition(0)  # a long name shows its start ("behind the…"), not its end
        for k in range(3):
            show_value(self.cell(row, POINT, k), plane.point[k])
            show_value(self.cell(row, NORMAL, k), plane.normal[k])
        show_value(self.cell(row, SLOW_BAND), plane.slow_band)

    def _current(self, row: int) -> bool:
        # A click can land between an edit and the queued refresh that removes its row.
        return row < len(self.limits.profile.safety.planes)

    def _remove(self, row: int) -> None:
        if self._current(row):
            self.limits.remove_plane(row)

    def _rename(self, row: int, name: str) -> None:
        if self._current(row) and name != self.limits.profile.safety.planes[row].name:  # editingFinished fires on focus-out too
            self.limits.update_plane(row, name=name)

    def _set_axis(self, row: int, key: str, k: int, value: float) -> None:
        if not self._current(row):
            return
        # From the model, not the neighbouring boxes: they show rounded values.
        vector = list(getattr(self.limits.profile.safety.planes[row], key))
        vector[k] = value
        self.limits.update_plane(row, **{key: unit(vector) if key == "normal" else tuple(vector)})
