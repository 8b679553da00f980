"""The safety panel edits LimitsModel, and the running pipeline enforces what it shows."""

from __future__ import annotations

import pytest

from telesim_gui.ui.panels import SafetyPanel, follow_pipeline_verdicts
from telesim_gui.ui.panels.plane_table import ENABLED, NORMAL, REMOVE

from .conftest import show


@pytest.fixture
def panel(qtbot, controller):
    return show(qtbot, SafetyPanel(controller.limits))


def collision_planes(controller) -> list[str]:
    return [name for name, _body, _band in controller.pipeline.collision.planes]


def test_unticking_a_plane_removes_it_from_the_pipelines_collision_check(panel, controller, qtbot):
    assert collision_planes(controller) == ["table", "behind the base"]
    panel.planes.cell(0, ENABLED).setChecked(False)
    assert controller.limits.profile.safety.planes[0].enabled is False
    qtbot.waitUntil(lambda: collision_planes(controller) == ["behind the base"])
    panel.planes.cell(0, ENABLED).setChecked(True)
    qtbot.waitUntil(lambda: collision_planes(controller) == ["table", "behind the base"])


def test_add_and_remove_plane_reach_the_pipeline(panel, controller, qtbot):
    assert panel.add_plane()
    qtbot.waitUntil(lambda: panel.planes.rowCount() == 3)
    qtbot.waitUntil(lambda: "plane 1" in collision_planes(controller))
    assert panel.planes.cellWidget(2, 1).text() == "plane 1"
    panel.planes.cell(2, REMOVE).click()
    qtbot.waitUntil(lambda: panel.planes.rowCount() == 2)
    qtbot.waitUntil(lambda: collision_planes(controller) == ["table", "behind the base"])


def test_a_normal_edited_one_component_at_a_time_stays_a_unit_vector(panel, controller, qtbot):
    panel.planes.cell(0, NORMAL, 1).setValue(1.0)  # (0, 0, 1) -> (0, 1, 1) / sqrt(2)
    normal = controller.limits.profile.safety.planes[0].normal
    assert normal == pytest.approx((0.0, 0.5 ** 0.5, 0.5 ** 0.5))
    qtbot.waitUntil(lambda: panel.planes.cell(0, NORMAL, 2).value() == pytest.approx(0.7071, abs=1e-4))


def test_speed_scale_box_sets_the_limiters_scale(panel, controller, qtbot):
    panel.speed_scale.setValue(0.25)
    qtbot.waitUntil(lambda: controller.pipeline.safety.limiter.speed_scale == 0.25)
    qtbot.waitUntil(lambda: panel.caps.item(0, 1).text() == f"{2.15 * 0.25:.3g}")


def test_a_velocity_cap_reaches_the_limiter(panel, controller, qtbot):
    panel.caps.cellWidget(2, 0).setValue(1.0)
    assert controller.limits.profile.arm.joints[2].velocity == 1.0
    qtbot.waitUntil(lambda: controller.pipeline.safety.limiter.vmax[2] == 1.0)


def test_joint_margin_and_workspace_reach_the_pipeline(panel, controller, qtbot):
    panel.joint_margin.setValue(0.08)
    panel.workspace[("max", 2)].setValue(0.5)
    qtbot.waitUntil(lambda: controller.pipeline.profile.safety.joint_margin == 0.08)
    qtbot.waitUntil(lambda: controller.pipeline.collision.workspace.max[2] == 0.5)


def test_a_refused_edit_snaps_back_and_says_why(panel, controller, qtbot):
    panel.speed_scale.setValue(0.0)
    qtbot.waitUntil(lambda: "speed_scale" in panel.rejection.text())
    assert "greater than 0" in panel.rejection.text()
    qtbot.waitUntil(lambda: panel.speed_scale.value() == 1.0)  # the value in force, not the typed one
    assert controller.limits.profile.safety.speed_scale == 1.0
    panel.speed_scale.setValue(0.5)  # a good edit clears the old refusal
    qtbot.waitUntil(lambda: panel.rejection.text() == "")


def test_the_panel_follows_edits_made_elsewhere(panel, controller, qtbot):
    controller.limits.set_workspace((-0.5, -0.1, -0.04), (0.5, 0.6, 0.55))
    qtbot.waitUntil(lambda: panel.workspace[("min", 0)].value() == -0.5)
    assert panel.workspace[("max", 2)].value() == 0.55


def test_a_margin_the_arm_is_outside_of_is_refused_by_the_pipeline_and_reverted(panel, controller, qtbot):
    follow_pipeline_verdicts(controller, panel)
    # At home shoulder_lift is at -1.57 in [-2.6, -0.79]: a 0.8 rad margin leaves it outside.
    panel.joint_margin.setValue(0.8)
    qtbot.waitUntil(lambda: "shoulder_lift_joint" in panel.rejection.text(), timeout=3000)
    assert controller.limits.profile.safety.joint_margin == 0.05
    assert panel.joint_margin.value() == 0.05
    assert controller.pipeline.profile.safety.joint_margin == 0.05


def test_a_closed_panel_stops_listening(qtbot, controller):
    before = len(controller.limits.changed._listeners)
    panel = SafetyPanel(controller.limits)
    assert len(controller.limits.changed._listeners) == before + 1
    panel.deleteLater()
    qtbot.waitUntil(lambda: len(controller.limits.changed._listeners) == before)
    assert controller.limits.set_speed_scale(0.5)  # no deleted widget is touched
