"""The safety planes as a table, one row per plane, every cell an editor bound to LimitsModel.

A normal the model refuses (no length, not finite) stays in its boxes as typed, marked as the
limits dialog marks a field, and the line under the table says which normal the plane still
uses: the plane in force is always the last valid one, and the next component typed builds on
what the boxes show, not on a vector the experimenter can no longer see.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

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
from telesim_gui.core.teleop.status import LimitsResult
from telesim_gui.ui.panels.limits_groups import PLANE_COLUMNS, set_up_plane_table
from telesim_gui.ui.panels.widgets import (
    MARKED_STYLE,
    CellNumberBox,
    mark_problem,
    refusal_label,
    show_checked,
    show_text,
    show_value,
)

ENABLED, NAME, POINT, NORMAL, SLOW_BAND, REMOVE = 0, 1, 2, 5, 8, 9
ROWS_SHOWN = 3  # rows the table is always tall enough for: an added plane must not be hidden
NAME_SAMPLE = "plane 10"
@dataclass(frozen=True)
class RefusedNormal:
    typed: tuple[float, float, float]  # what the boxes show, as typed
    kept: tuple[float, float, float]  # the normal the plane still uses
    why: str  # the model's refusal



def shown_vector(vector) -> str:
    return "(" + ", ".join(f"{c + 0.0:.4g}" for c in vector) + ")"  # + 0.0: no "-0"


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
        self.refused: dict[int, RefusedNormal] = {}  # by row: a normal typed and not applied
        self.problem = refusal_label("plane-problem")  # the safety panel puts it under the table
        self._taken: deque[LimitsResult] = deque(maxlen=16)  # refusals this table says itself
        set_up_plane_table(self)
        self.setStyleSheet(MARKED_STYLE)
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
        self._say_refused()

    def took(self, refused: LimitsResult) -> bool:
        """Is `refused` a normal's refusal this table already says (marked, and under it)? The
        panel's own refusal line then stays quiet: one message per refusal."""
        if any(r is refused for r in self._taken):
            self._taken.remove(refused)
            return True
        return False

    def _rebuild(self, rows: int) -> None:
        # Rows shift after an add or remove: a typed normal must not move to another plane.
        self.refused.clear()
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
        refused = self.refused.get(row)
        if refused is not None and refused.kept != plane.normal:
            # Changed elsewhere (the limits dialog saved, the pipeline reverted): what was typed
            # was about a normal that is no longer the one in force.
            del self.refused[row]
            refused = None
        normal = refused.typed if refused is not None else plane.normal
        for k in range(3):
            show_value(self.cell(row, POINT, k), plane.point[k])
            show_value(self.cell(row, NORMAL, k), normal[k])
            # The whole normal is refused, so all its boxes are marked, as in the dialog.
            mark_problem(self.cell(row, NORMAL, k), refused.why if refused is not None else "")
        show_value(self.cell(row, SLOW_BAND), plane.slow_band)

    def _say_refused(self) -> None:
        planes = self.limits.profile.safety.planes
        self.problem.setText("\n".join(
            f"Plane {row + 1} ({planes[row].name}) still uses normal {shown_vector(r.kept)}: {r.why}"
            for row, r in sorted(self.refused.items()) if row < len(planes)))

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
        if key == "normal":
            self._set_normal(row, k, value)
            return
        # From the model, not the neighbouring boxes: they show rounded values.
        vector = list(getattr(self.limits.profile.safety.planes[row], key))
        vector[k] = value
        self.limits.update_plane(row, **{key: tuple(vector)})

    def _set_normal(self, row: int, k: int, value: float) -> None:
        """The whole normal goes live, scaled to unit length, or nothing does: the plane in
        force stays the last valid one, and the boxes keep what was typed, marked."""
        kept = self.limits.profile.safety.planes[row].normal
        refused = self.refused.get(row)
        # On what the boxes show: the typed normal while one is refused, else the model's (the
        # boxes show rounded values).
        typed = list(refused.typed if refused is not None else kept)
        typed[k] = value
        refusal = self._refusal_of(lambda: self.limits.update_plane(row, normal=unit(typed)))
        if refusal is None:
            self.refused.pop(row, None)
        else:
            self._taken.append(refusal)
            self.refused[row] = RefusedNormal(tuple(typed), kept, refusal.message)
        # This row only: a whole refresh could rebuild the table under the box whose signal
        # this is (the model's news reaches refresh() later, queued).
        self._show(row, self.limits.profile.safety.planes[row])
        self._say_refused()

    def _refusal_of(self, edit: Callable[[], bool]) -> LimitsResult | None:
        """None if `edit` applied; else the model's refusal of it (the model judges at once)."""
        heard: list[LimitsResult] = []
        self.limits.rejected.connect(heard.append)
        try:
            applied = edit()
        finally:
            self.limits.rejected.disconnect(heard.append)
        if applied:
            return None
        return heard[0] if heard else LimitsResult(False, "refused by the limits model", self.limits.profile)
