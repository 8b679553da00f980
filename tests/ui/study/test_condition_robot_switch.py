"""A study condition that names the robot not open switches it the way the Robot box does
(ui/robot_switch.py): the loading state shows, and edits made in the docks and not saved are
offered for saving first — a condition never throws them away unasked.

The conditions go between the UR3 and a copy of it under another name (quick to load)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from PySide6.QtWidgets import QMessageBox

from telesim_gui.ui.robot_switch import LOADING, UNSAVED_NAME
from tests.ui.dialogs import question
from tests.ui.windows import window_in_own_folders

from .conftest import activate, begin, write_protocol

REPO = Path(__file__).resolve().parents[3]
LAB = "ur3_lab"


@pytest.fixture(scope="module")
def lab_profile(tmp_path_factory) -> Path:
    """The UR3 under another name, in a lab folder of its own."""
    path = tmp_path_factory.mktemp("lab") / f"{LAB}.yaml"
    raw = yaml.safe_load((REPO / "robots" / "ur3_t42.yaml").read_text())
    raw["name"] = LAB
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    with window_in_own_folders(tmp_path_factory, offer_recovery=False) as (win, _base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    shared_window.study_link.mode.end()
    activate(qtbot, shared_window, owned=False)
    _ready(qtbot, shared_window)
    return shared_window


def _ready(qtbot, win) -> None:
    qtbot.waitUntil(lambda: win.controls.robot_switch.loading is None, timeout=120_000)
    assert win.controller.wait_ready(120), win.controller.error
    qtbot.waitUntil(lambda: win.twin_view.has_frame and not win.twin_view.greyed, timeout=120_000)


def _other(win, lab_profile) -> tuple[str, str]:
    """(ref, label) of the robot that is not open: the UR3 or its copy."""
    return (str(lab_profile), LAB) if win.session.loaded.label == "ur3_t42" else ("ur3_t42", "ur3_t42")


def _begin_condition_on(win, tmp_path, robot: str, number: int) -> None:
    protocol = write_protocol(tmp_path / f"pilot-{number}.yaml", conditions=[
        {"name": "A", "robot": robot, "controller": "keyboard"}])
    win.study_link.mode.open(str(protocol), tmp_path / "study")
    begin(win.study_link.mode, number)


def test_a_condition_on_the_other_robot_shows_loading_as_the_robot_box_does(qtbot, window, tmp_path, lab_profile):
    titles = {key: dock.windowTitle() for key, dock in window.docks.docks.items()}
    ref, label = _other(window, lab_profile)
    _begin_condition_on(window, tmp_path, ref, 1)
    assert question(window, UNSAVED_NAME) is None  # nothing was edited: nothing to ask
    # Right after the (blocking) open: the switcher's loading state, not a bare open_profile.
    assert window.controls.robot_switch.loading == ref
    assert window.twin_view.faults.get(LOADING, "").startswith(f"loading {ref}…")
    assert all("loading" in window.docks.docks[key].windowTitle() for key in ("safety", "gripper", "pipeline"))
    assert window.session.loaded.label == label
    _ready(qtbot, window)
    assert {key: dock.windowTitle() for key, dock in window.docks.docks.items()} == titles
    assert not window.study_link.panel.condition_problems.isVisibleTo(window)  # all set up


def test_unsaved_dock_edits_are_offered_before_a_condition_switches_the_robot(qtbot, window, tmp_path, lab_profile):
    old = window.session.loaded.label
    window.controller.limits.set_speed_scale(0.5)  # what the Safety dock's field does
    ref, label = _other(window, lab_profile)
    _begin_condition_on(window, tmp_path, ref, 2)
    qtbot.waitUntil(lambda: question(window, UNSAVED_NAME) is not None, timeout=5000)
    box = question(window, UNSAVED_NAME)
    assert "safety limits" in box.text() and ref in box.text()
    box.button(QMessageBox.StandardButton.Cancel).click()
    shown = window.study_link.panel.condition_problems
    qtbot.waitUntil(lambda: shown.isVisibleTo(window), timeout=5000)
    assert "Condition A: not set up — the edits are kept (unsaved)" in shown.text()
    assert window.session.loaded.label == old  # not switched, the edit kept
    assert window.controller.limits.profile.safety.speed_scale == 0.5
    # Discard: the condition's robot opens through the switcher, loading shown.
    window.study_link.mode.end()
    _begin_condition_on(window, tmp_path, ref, 3)
    qtbot.waitUntil(lambda: question(window, UNSAVED_NAME) is not None, timeout=5000)
    question(window, UNSAVED_NAME).button(QMessageBox.StandardButton.Discard).click()
    assert window.controls.robot_switch.loading == ref  # the answer switches at once, loading shown
    assert window.session.loaded.label == label
    _ready(qtbot, window)
    qtbot.waitUntil(lambda: not shown.isVisibleTo(window), timeout=5000)  # the condition is set up now
