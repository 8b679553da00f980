"""The docks' entry point: one panel per dock, with the pipeline's refusals wired to the model."""

from __future__ import annotations

from telesim_gui.ui.docks import Docks
from telesim_gui.ui.panels import build_all


def test_one_panel_per_dock_and_they_stop_polling(qtbot, controller):
    panels = build_all(controller)
    for panel in panels.values():
        qtbot.addWidget(panel)
    assert set(panels) == {"connection", "safety", "gripper", "pipeline", "plots"}
    for key in ("connection", "gripper", "pipeline", "plots"):
        panels[key].stop()
        assert not panels[key].timer.isActive()


def test_the_dock_keys_are_the_panel_keys(qtbot, controller):
    from PySide6.QtWidgets import QMainWindow
    window = QMainWindow()
    qtbot.addWidget(window)
    docks = Docks(window)
    docks.attach(controller)
    assert set(docks.panels) == set(docks.docks)
    docks.detach()


def test_a_refusal_by_the_pipeline_reverts_the_model(qtbot, controller):
    panels = build_all(controller)
    for panel in panels.values():
        qtbot.addWidget(panel)
    controller.limits.set_joint_margin(0.8)  # outside it at home: the pipeline refuses
    qtbot.waitUntil(lambda: controller.limits.profile.safety.joint_margin == 0.05, timeout=3000)
    qtbot.waitUntil(lambda: "shoulder_lift_joint" in panels["safety"].rejection.text())
