"""A plane normal the model refuses, typed in the Safety dock: it stays as typed, marked as the
limits dialog marks a field, the dock says which normal the plane still uses, and nothing of it
reaches the running pipeline; the next valid component clears the mark and goes live."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication

from telesim_gui.ui.dialogs.limits_dialog import LimitsDialog
from telesim_gui.ui.panels import SafetyPanel
from telesim_gui.ui.panels.plane_table import NORMAL, SLOW_BAND
from telesim_gui.ui.panels.widgets import MARKED_STYLE

TABLE = 0  # the UR3's first plane, "table", normal (0, 0, 1)


@pytest.fixture
def panel(qtbot, controller):
    p = SafetyPanel(controller.limits)
    qtbot.addWidget(p)
    p.show()
    qtbot.waitExposed(p)
    return p


def type_into(qtbot, box, text: str) -> None:
    """As a person does: select what the box holds, type, press Enter (the box commits then)."""
    box.setFocus()
    box.selectAll()
    qtbot.keyClicks(box, text)
    qtbot.keyClick(box, Qt.Key.Key_Return)


def normal_boxes(panel, row: int = TABLE) -> list:
    return [panel.planes.cell(row, NORMAL, k) for k in range(3)]


def in_force(controller, row: int = TABLE) -> tuple:
    return controller.limits.profile.safety.planes[row].normal


def running(controller, row: int = TABLE) -> tuple:
    return controller.pipeline.profile.safety.planes[row].normal


def test_a_zero_normal_stays_as_typed_marked_and_the_plane_keeps_its_normal(panel, controller, qtbot):
    z = normal_boxes(panel)[2]
    type_into(qtbot, z, "0")
    QApplication.processEvents()  # the model's news, queued, reaches the panel
    assert z.value() == 0.0  # as typed, not snapped back to 1
    assert all(box.property("problem") is True for box in normal_boxes(panel))
    assert "must be a unit vector (its length is 0)" in z.toolTip()
    line = panel.planes.problem.text()
    assert line.startswith("Plane 1 (table) still uses normal (0, 0, 1): ") and "its length is 0" in line
    assert panel.planes.problem.isVisibleTo(panel)
    assert panel.rejection.text() == ""  # said once, under the table
    assert in_force(controller) == (0.0, 0.0, 1.0)
    assert running(controller) == (0.0, 0.0, 1.0)


def test_a_valid_normal_after_a_refused_one_clears_the_mark_and_goes_live(panel, controller, qtbot):
    x, _y, z = normal_boxes(panel)
    type_into(qtbot, z, "0")  # (0, 0, 0): refused
    type_into(qtbot, x, "1")  # on what the boxes show: (1, 0, 0), not (1, 0, 1) / sqrt 2
    assert in_force(controller) == (1.0, 0.0, 0.0)
    qtbot.waitUntil(lambda: running(controller) == (1.0, 0.0, 0.0), timeout=5000)
    QApplication.processEvents()
    assert [box.value() for box in normal_boxes(panel)] == [1.0, 0.0, 0.0]
    assert not any(box.property("problem") for box in normal_boxes(panel))
    assert all(box.toolTip() == "" for box in normal_boxes(panel))
    assert panel.planes.problem.text() == ""


def test_while_a_normal_is_refused_the_planes_other_edits_go_live_with_the_kept_normal(panel, controller, qtbot):
    type_into(qtbot, normal_boxes(panel)[2], "0")
    type_into(qtbot, panel.planes.cell(TABLE, SLOW_BAND), "0.1")
    qtbot.waitUntil(lambda: controller.pipeline.profile.safety.planes[TABLE].slow_band == 0.1, timeout=5000)
    assert running(controller) == (0.0, 0.0, 1.0)
    QApplication.processEvents()
    assert normal_boxes(panel)[2].value() == 0.0 and normal_boxes(panel)[2].property("problem") is True
    assert "still uses normal (0, 0, 1)" in panel.planes.problem.text()


def test_a_normal_changed_elsewhere_replaces_the_refused_one(panel, controller, qtbot):
    type_into(qtbot, normal_boxes(panel)[2], "0")
    controller.limits.update_plane(TABLE, normal=(0.0, 1.0, 0.0))  # as a saved limits dialog would
    qtbot.waitUntil(lambda: [box.value() for box in normal_boxes(panel)] == [0.0, 1.0, 0.0])
    assert not any(box.property("problem") for box in normal_boxes(panel))
    assert panel.planes.problem.text() == ""


def test_the_dock_marks_a_field_as_the_limits_dialog_does(panel, controller, qtbot):
    dialog = LimitsDialog(controller.loaded)
    qtbot.addWidget(dialog)
    assert "problem" in MARKED_STYLE
    assert panel.planes.styleSheet() == dialog.styleSheet() == MARKED_STYLE
