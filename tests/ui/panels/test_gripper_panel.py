"""The gripper panel edits the gripper limits, and the commands that leave carry them."""

from __future__ import annotations

import pytest

from telesim_gui.ui.panels import GripperPanel

from .conftest import show


@pytest.fixture
def panel(qtbot, controller):
    return show(qtbot, GripperPanel(controller.limits, controller.gripper_output))


def test_force_limit_reaches_the_profile_and_the_next_gripper_command(panel, controller, qtbot):
    assert panel.force_limit.value() == 30.0
    panel.force_limit.setValue(20.0)
    assert controller.limits.profile.gripper.force_limit_pct == 20.0
    qtbot.waitUntil(lambda: controller.latest.get().gripper.force_limit_pct == 20.0)


def test_one_offset_per_finger_from_the_profile(panel, controller, qtbot):
    assert set(panel.offsets) == {"left", "right"}
    assert panel.offsets["left"].value() == 20.0 and panel.offsets["right"].value() == 10.0
    panel.offsets["right"].setValue(12.5)
    assert controller.limits.profile.gripper.offsets == {"left": 20.0, "right": 12.5}


def test_command_range_edits_and_a_crossed_range_is_refused(panel, controller, qtbot):
    panel.command_max.setValue(100.0)
    assert controller.limits.profile.gripper.command_max == 100.0
    qtbot.waitUntil(lambda: controller.pipeline.gripper.gripper.command_max == 100.0)
    panel.command_min.setValue(150.0)
    qtbot.waitUntil(lambda: "command_min" in panel.rejection.text())
    qtbot.waitUntil(lambda: panel.command_min.value() == 0.0)
    assert controller.limits.profile.gripper.command_min == 0.0


def test_live_position_and_load_follow_the_gripper(panel, controller, qtbot):
    qtbot.waitUntil(lambda: panel.position.text() == "0.0 deg")
    assert panel.state.text() == "connected"
    controller.set_engaged(True)
    controller.virtual.set_grip(1.0)  # close on the simulated cube: load rises to the limit
    qtbot.waitUntil(lambda: panel.load.text() == "30 %", timeout=5000)
    assert float(panel.position.text().split()[0]) > 0.0
