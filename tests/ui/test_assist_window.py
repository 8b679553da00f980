"""The twin's help in the real window (its pipeline process, the virtual controller there): the A
key holds the assist input and focus loss lets it go; the overlay and the status line show what
the twin does and clear when it stops; the Assistance box sets the mode and is disabled while a
study phase decides it."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import QApplication

from telesim_gui.core.task.assist.assisted_source import AssistState
from telesim_gui.core.teleop import requests as rq
from telesim_gui.ui.assist_view import overlay_text, status_text
from tests.ui.study.conftest import activate
from tests.ui.windows import window_in_own_folders

CUBE = (0.25, 0.30, -0.015)
WAIT_MS = 30_000  # generous: a loaded 2-core machine; nothing is timed


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    with window_in_own_folders(tmp_path_factory) as (win, _base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    activate(qtbot, shared_window, owned=False)
    assert shared_window.controller.wait_ready(120)
    shared_window.twin_view.setFocus()
    return shared_window


def _assist_input(window) -> bool:
    snap = window.controller.snapshot
    return bool(snap and snap.virtual_assist)


def test_the_a_key_holds_the_assist_input_and_focus_loss_lets_it_go(qtbot, window):
    qtbot.keyPress(window.twin_view, Qt.Key.Key_A)
    qtbot.waitUntil(lambda: _assist_input(window), timeout=WAIT_MS)
    assert window.input_guard.assist_held
    qtbot.keyRelease(window.twin_view, Qt.Key.Key_A)
    qtbot.waitUntil(lambda: not _assist_input(window), timeout=WAIT_MS)
    qtbot.keyPress(window.twin_view, Qt.Key.Key_A)
    qtbot.waitUntil(lambda: _assist_input(window), timeout=WAIT_MS)
    QApplication.sendEvent(window, QEvent(QEvent.Type.WindowDeactivate))  # another window took the keyboard
    qtbot.waitUntil(lambda: not _assist_input(window), timeout=WAIT_MS)
    assert not window.input_guard.assist_held


def test_the_overlay_and_the_status_line_follow_the_twins_help(qtbot, window):
    c = window.controller
    box = window.docks.panels["connection"].assist_box
    c.submit(rq.PlaceCube("right", CUBE))
    box.choose("assisted_grasp")
    qtbot.waitUntil(lambda: c.assist_state.mode == "assisted_grasp" and not box.waiting, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.assist.label.text() == "assisted grasp: ready", timeout=WAIT_MS)
    assert window.twin_view.assist_overlay == ""
    window.engage_action.trigger()
    qtbot.waitUntil(lambda: c.status().engaged, timeout=WAIT_MS)
    box.choose("blend")  # engaged: refused, said in the box, which stays on the running mode
    qtbot.waitUntil(lambda: "disengaged" in box.message.text(), timeout=WAIT_MS)
    box.poll()
    assert box.combo.currentData() == "assisted_grasp"
    start = np.asarray(c.virtual.pose()[0])
    for point in np.linspace(start, np.add(CUBE, (0.0, 0.0, 0.07)), 36)[1:]:
        c.virtual.move_to(point)
        qtbot.waitUntil(lambda p=point: c.target is not None and np.linalg.norm(c.target[0] - p) < 0.01,
                        timeout=WAIT_MS)
    qtbot.waitUntil(lambda: c.status().hold_reason == "", timeout=WAIT_MS)
    qtbot.keyPress(window.twin_view, Qt.Key.Key_A)
    qtbot.waitUntil(lambda: window.twin_view.assist_overlay.startswith("ASSIST · right · "), timeout=WAIT_MS)
    assert window.assist.label.text() == window.twin_view.assist_overlay
    qtbot.keyRelease(window.twin_view, Qt.Key.Key_A)  # let go: the twin hands back at once
    qtbot.waitUntil(lambda: window.twin_view.assist_overlay == "", timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.assist.label.text() == "assisted grasp: ready (the assist input was let go)",
                    timeout=WAIT_MS)
    window.engage_action.trigger()
    qtbot.waitUntil(lambda: not c.status().engaged, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: box.message.text() == "", timeout=WAIT_MS)  # disengaged: the refusal is old
    box.choose("direct")
    qtbot.waitUntil(lambda: c.assist_state.mode == "direct" and window.assist.label.text() == "", timeout=WAIT_MS)


def test_the_words_for_each_state():
    assert overlay_text(AssistState("assisted_grasp", True, "cube_2", 1.0, 1.0, "descending")) == \
        "ASSIST · cube_2 · descending"
    assert overlay_text(AssistState("blend", True, "cube_1", 0.8, 0.35, "blending")) == "BLEND 0.35 → cube_1"
    assert overlay_text(AssistState("blend", False, "cube_1", 0.8, 0.0, "", "faded")) == ""
    assert status_text(AssistState("blend", False, note="disengaged")) == "blend: ready (disengaged)"
    assert status_text(AssistState()) == ""
