"""A refused limits edit is said once, on the panel whose settings it was about: the Safety and
Gripper panels share one LimitsModel, so every refusal reaches both."""

from __future__ import annotations

import pytest

from telesim_gui.core.teleop.status import GRIPPER, SAFETY, edited_part
from telesim_gui.ui.panels import GripperPanel, SafetyPanel, follow_pipeline_verdicts

from .conftest import show


def shown(panel) -> list[str]:
    """Every refusal `panel` puts in its red line from now on (a later one would hide an earlier)."""
    texts: list[str] = []
    set_text = panel.rejection.setText
    panel.rejection.setText = lambda text: (texts.append(text), set_text(text))[-1]
    return texts


@pytest.fixture
def panels(qtbot, controller):
    safety = show(qtbot, SafetyPanel(controller.limits))
    gripper = show(qtbot, GripperPanel(controller.limits, controller.gripper_output))
    return safety, gripper


def settle(qtbot, safety, gripper) -> None:
    """A good edit after the refusals: once both panels have cleared their line for it, each has
    had every refusal before it (the model's news reaches a panel in order)."""
    safety.speed_scale.setValue(0.5)
    qtbot.waitUntil(lambda: safety.rejection.text() == "" and gripper.rejection.text() == "")


def test_a_schema_refusal_shows_on_its_own_panel_only(panels, qtbot):
    safety, gripper = panels
    on_safety, on_gripper = shown(safety), shown(gripper)
    gripper.command_min.setValue(150.0)  # above command_max: the schema refuses it
    safety.speed_scale.setValue(0.0)  # the schema wants a scale above 0
    qtbot.waitUntil(lambda: bool(on_safety and on_gripper))
    settle(qtbot, safety, gripper)
    assert len(on_safety) == 1 and "speed_scale" in on_safety[0]
    assert len(on_gripper) == 1 and "command_min" in on_gripper[0]


def test_the_pipelines_refusal_shows_on_the_safety_panel(panels, controller, qtbot):
    safety, gripper = panels
    on_gripper = shown(gripper)
    follow_pipeline_verdicts(controller, safety)
    safety.joint_margin.setValue(0.8)  # leaves shoulder_lift outside its range: the pipeline refuses
    qtbot.waitUntil(lambda: "shoulder_lift_joint" in safety.rejection.text(), timeout=3000)
    settle(qtbot, safety, gripper)
    assert on_gripper == []


def test_the_part_an_edit_was_about(controller):
    before = controller.limits.profile.model_dump(mode="python")
    gripper_only = controller.limits.profile.model_dump(mode="python")
    gripper_only["gripper"]["command_min"] = 150.0
    both = controller.limits.profile.model_dump(mode="python")
    both["gripper"]["command_min"] = 150.0
    both["safety"]["speed_scale"] = 0.0
    assert edited_part(before, gripper_only) == GRIPPER
    assert edited_part(before, both) == SAFETY  # the one that can stop the arm speaks
    assert edited_part(before, before) == SAFETY
