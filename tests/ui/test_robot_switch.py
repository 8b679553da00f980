"""Robot switching that says what happens: the Robot box never names a robot that is not open,
the old picture is greyed with "loading ROBOT…" while the docks and labels say loading (never
"stopped" or "nan"), and edits made in the docks are offered for saving before they are lost.

The switches go between the UR3 and a copy of it under another name (quick to load); Baxter
loads the same way, only slower."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QMessageBox

from telesim_gui.core.config.registry import load_profile
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.robot_switch import LOADING, UNSAVED_NAME
from tests.ui.windows import window_in_own_folders

from .dialogs import question

REPO = Path(__file__).resolve().parents[2]
LAB = "ur3_lab"


@pytest.fixture(scope="module")
def lab_profile(tmp_path_factory):
    """The UR3 under another name, in a lab folder of its own."""
    path = tmp_path_factory.mktemp("lab") / f"{LAB}.yaml"
    shutil.copy(REPO / "robots" / "ur3_t42.yaml", path)
    raw = yaml.safe_load(path.read_text())
    raw["name"] = LAB
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    with window_in_own_folders(tmp_path_factory, offer_recovery=False) as (win, base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    win = shared_window
    win.show()
    qtbot.waitExposed(win)
    if win.session is None:  # a test left the problems page up
        win.controls.robot_switch.switch("ur3_t42")
    _ready(qtbot, win)
    return win


def _other(win, lab_profile) -> tuple[str, str]:
    """(ref, label) of the robot that is not open: the UR3 or its copy."""
    return (str(lab_profile), LAB) if win.session.loaded.label == "ur3_t42" else ("ur3_t42", "ur3_t42")


def _ready(qtbot, win) -> None:
    qtbot.waitUntil(lambda: win.controls.robot_switch.loading is None, timeout=120_000)
    assert win.controller.wait_ready(120), win.controller.error
    qtbot.waitUntil(lambda: win.twin_view.has_frame and not win.twin_view.greyed, timeout=120_000)


def _record(win, seen: list) -> QTimer:
    """Every text the status bar's pipeline label shows, sampled faster than it changes."""
    timer = QTimer(win)
    timer.timeout.connect(lambda: seen.append(win.pipeline_label.text()))
    timer.start(40)
    return timer


def test_an_unknown_robot_leaves_the_robot_box_naming_no_robot(qtbot):
    win = MainWindow(robot="nosuch", remember=False, offer_recovery=False)
    qtbot.addWidget(win)
    assert win.stack.currentWidget() is win.problems_view
    box = win.profile_box
    assert box.currentIndex() == -1 and box.currentText() == ""
    assert box.placeholderText() in ("none", "nosuch (invalid)")  # the latter with open_profile's own line
    win.close()


def test_while_loading_the_pipeline_label_says_loading_not_stopped_or_nan(qtbot, window, lab_profile):
    """Needs main_window.py's _refresh_status to use pipeline_health.pipeline_text."""
    seen: list[str] = []
    timer = _record(window, seen)
    window.controls.robot_switch.request(_other(window, lab_profile)[0])
    seen.append(window.pipeline_label.text())
    _ready(qtbot, window)
    qtbot.waitUntil(lambda: "Hz" in window.pipeline_label.text(), timeout=10_000)
    timer.stop()
    assert any("loading" in text for text in seen)
    assert not [text for text in seen if "stopped" in text or "nan" in text]


def test_switching_greys_the_old_picture_and_says_loading_in_the_docks(qtbot, window, lab_profile):
    titles = {key: dock.windowTitle() for key, dock in window.docks.docks.items()}
    old = window.session.loaded.label
    ref, label = _other(window, lab_profile)
    window.controls.robot_switch.request(ref)
    assert question(window, UNSAVED_NAME) is None  # nothing was edited: nothing to ask
    # Right after the (blocking) open: the old picture is there, greyed, and says what happens.
    fault = window.twin_view.faults.get(LOADING, "")
    assert fault.startswith(f"loading {ref}…") and f"{old}'s" in fault
    assert window.twin_view.greyed and window.twin_view.has_frame
    assert all("loading" in window.docks.docks[key].windowTitle() for key in ("safety", "gripper", "pipeline"))
    assert window.session.loaded.label == label
    _ready(qtbot, window)
    assert {key: dock.windowTitle() for key, dock in window.docks.docks.items()} == titles
    assert all(panel.isEnabled() for panel in window.docks.panels.values())
    assert "ready" in window.statusBar().currentMessage()


def _ask_switch(qtbot, win, ref) -> QMessageBox:
    win.controls.robot_switch.request(ref)
    qtbot.waitUntil(lambda: question(win, UNSAVED_NAME) is not None, timeout=5000)
    return question(win, UNSAVED_NAME)


def test_unsaved_dock_edits_are_offered_for_saving_before_a_switch(qtbot, window, lab_profile):
    if window.session.loaded.label != "ur3_t42":
        window.controls.robot_switch.switch("ur3_t42")
        _ready(qtbot, window)
    window.controller.limits.set_speed_scale(0.5)  # what the Safety dock's field does
    box = _ask_switch(qtbot, window, str(lab_profile))
    assert "safety limits" in box.text() and str(lab_profile) in box.text()
    box.button(QMessageBox.StandardButton.Cancel).click()
    qtbot.waitUntil(lambda: question(window, UNSAVED_NAME) is None, timeout=5000)
    assert window.session.loaded.label == "ur3_t42"  # not switched, the edit kept
    assert window.controller.limits.profile.safety.speed_scale == 0.5
    # Save…: the limits dialog opens on the edit; once it saved, the switch goes on.
    box = _ask_switch(qtbot, window, str(lab_profile))
    box.button(QMessageBox.StandardButton.Save).click()
    qtbot.waitUntil(lambda: getattr(window, "limits_dialog", None) is not None
                    and window.limits_dialog.isVisible(), timeout=5000)
    window.limits_dialog.save_limits()
    qtbot.waitUntil(lambda: window.session.loaded.label == LAB, timeout=60_000)
    assert load_profile("ur3_t42", deep=False).profile.safety.speed_scale == 0.5  # in the user's copy
    _ready(qtbot, window)
    # Discard: switched, and the file keeps what it had.
    window.controller.limits.set_speed_scale(0.25)
    box = _ask_switch(qtbot, window, "ur3_t42")
    box.button(QMessageBox.StandardButton.Discard).click()
    qtbot.waitUntil(lambda: window.session.loaded.label == "ur3_t42", timeout=60_000)
    assert load_profile(str(lab_profile), deep=False).profile.safety.speed_scale == 1.0
    _ready(qtbot, window)


def test_a_switch_to_a_broken_profile_names_it_invalid_not_the_old_robot(qtbot, window, tmp_path):
    # Each test has its own user folder: a copy saved by an earlier test is not on disk here.
    window.controller.limits.replace(load_profile(window.session.loaded.label, deep=False).profile)
    bad = tmp_path / "broken.yaml"
    bad.write_text("schema_version: 1\nname: broken\n")
    window.controls.robot_switch.request(str(bad))
    assert window.stack.currentWidget() is window.problems_view
    assert window.profile_box.currentIndex() == -1
    assert window.profile_box.placeholderText() == f"{bad} (invalid)"
    assert window.controls.robot_switch.loading is None and not window.twin_view.faults.get(LOADING)
