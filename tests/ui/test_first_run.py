"""A first run that explains itself: the getting-started card over the twin view (shown on the
first start and whenever nothing is connected or engaged, hidden by engaging, never holding the
keys the E-stop needs), and the app's own line, not Qt's abort, when there is no display."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication, QWidget

from telesim_gui.core.app_settings import AppSettings
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.pipeline_calls import estop_latched


def _open(qtbot, **kwargs) -> MainWindow:
    win = MainWindow(robot="ur3_t42", offer_recovery=False, **kwargs)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    assert win.controller.wait_ready(120), win.controller.error
    return win


def test_the_card_shows_on_the_first_start_hides_when_engaged_and_takes_no_keys(qtbot):
    win = _open(qtbot, remember=True)  # the test's own (empty) config folder: a first start
    card = win.first_run
    qtbot.waitUntil(card.isVisible, timeout=5000)
    text = card.text.text()
    for words in ("Engage", "Space or Esc", "E-stop", "Ctrl+R", "target", "safety planes", "workspace", "F1",
                  "<b>A</b> held"):
        assert words in text, words
    assert card.geometry().right() < win.twin_view.width()  # inside the view, not cut off
    for widget in (card, *card.findChildren(QWidget)):
        assert widget.focusPolicy() == Qt.FocusPolicy.NoFocus, widget
    win.engage_action.trigger()
    qtbot.waitUntil(lambda: win.controller.status().engaged, timeout=10_000)
    qtbot.waitUntil(lambda: not card.isVisible(), timeout=5000)  # never over an arm that moves
    win.engage_action.trigger()
    qtbot.waitUntil(lambda: not win.controller.status().engaged, timeout=10_000)
    qtbot.waitUntil(card.isVisible, timeout=5000)  # nothing connected, nothing engaged: back
    # "Got it" hides it without taking the keys: Space is still the E-stop's.
    win.twin_view.setFocus()
    qtbot.waitUntil(win.twin_view.hasFocus, timeout=2000)
    qtbot.mouseClick(card.got_it, Qt.MouseButton.LeftButton)
    assert not card.isVisible()
    assert QApplication.focusWidget() is win.twin_view  # the click took no focus
    qtbot.keyClick(QApplication.focusWidget(), Qt.Key.Key_Space)
    assert estop_latched(win.controller)
    qtbot.wait(3 * 300)
    assert not card.isVisible()  # dismissed stays dismissed
    win.close()
    assert AppSettings.load()[0].first_run_seen  # remembered: the next start is not a first one


def test_a_returning_user_with_a_source_connected_gets_no_card(qtbot, user_dirs):
    settings = AppSettings(first_run_seen=True)
    settings.save()
    win = _open(qtbot, remember=True, devices={"source": "script:figure8"})
    qtbot.waitUntil(lambda: not win.controller.source_is_virtual, timeout=20_000)
    qtbot.wait(3 * 300)
    assert not win.first_run.isVisible()
    win.close()


def _without_display() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    return env


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a display is checked for on Linux only")
@pytest.mark.parametrize("display", [None, ":97"])  # none at all; one that no X server serves
def test_no_display_is_one_line_and_bad_input_not_a_qt_abort(display):
    env = _without_display()
    if display:
        env["DISPLAY"] = display
    for command in ([], ["replay", "nothing.mcap"]):
        done = subprocess.run([sys.executable, "-m", "telesim_gui", *command], env=env, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1, lines
        assert ("no display" in lines[0] if display is None else f"X display '{display}'" in lines[0])
        assert "xvfb-run" in lines[0] and "Reinstalling" not in lines[0]


def test_the_display_check_lets_headless_platforms_and_wayland_through(tmp_path):
    from telesim_gui.commands.window import display_problem

    assert display_problem({"QT_QPA_PLATFORM": "offscreen"}) is None
    socket = tmp_path / "wayland-0"
    socket.touch()
    assert display_problem({"WAYLAND_DISPLAY": "wayland-0", "XDG_RUNTIME_DIR": str(tmp_path)}) is None
    assert "WAYLAND_DISPLAY" in display_problem({"QT_QPA_PLATFORM": "wayland"})
    assert display_problem({}, platform="darwin") is None
    assert "\n" not in display_problem({})  # one line
