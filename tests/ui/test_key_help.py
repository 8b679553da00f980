"""The keyboard help: F1 and ? open it, it lists every shortcut the window has (read from the
window, so it cannot go stale), it keeps no keys from the E-stop, and the status bar's hint at
start fits and points at it."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QApplication

from telesim_gui.ui.input_guard_filter import VIRTUAL_KEYS
from telesim_gui.ui.key_help import key_text
from telesim_gui.ui.pipeline_calls import estop_latched
from telesim_gui.ui.virtual_keys import HELP
from tests.ui.windows import window_in_own_folders


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    with window_in_own_folders(tmp_path_factory, offer_recovery=False) as (win, base):
        win.resize(1366, 740)
        win.start_message = win.statusBar().currentMessage()
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    win = shared_window
    win.show()
    qtbot.waitExposed(win)
    win.windowHandle().requestActivate()
    qtbot.waitUntil(win.isActiveWindow, timeout=5000)
    help_ = win.controls.key_help
    if help_ is not None:
        help_.hide()
    return win


def _press(qtbot, win, key) -> None:
    win.twin_view.setFocus()
    qtbot.waitUntil(win.twin_view.hasFocus, timeout=2000)
    qtbot.keyClick(QApplication.focusWidget(), key)


def _listed(win) -> str:
    table = win.controls.key_help.table
    return "\n".join(f"{table.item(r, 0).text()}\t{table.item(r, 1).text() if table.item(r, 1) else ''}"
                     for r in range(table.rowCount()))


@pytest.mark.parametrize("key", [Qt.Key.Key_F1, Qt.Key.Key_Question])
def test_f1_and_question_mark_open_the_help_and_close_it_again(qtbot, window, key):
    _press(qtbot, window, key)
    qtbot.waitUntil(lambda: window.controls.key_help is not None and window.controls.key_help.isVisible(),
                    timeout=5000)
    _press(qtbot, window, key)
    qtbot.waitUntil(lambda: not window.controls.key_help.isVisible(), timeout=5000)


def test_the_help_lists_every_shortcut_of_the_window(qtbot, window):
    _press(qtbot, window, Qt.Key.Key_F1)
    qtbot.waitUntil(lambda: window.controls.key_help is not None and window.controls.key_help.isVisible(),
                    timeout=5000)
    listed = _listed(window)
    rows = {line.split("\t")[0] for line in listed.splitlines()}
    shortcuts = [(a.text(), key_text(k)) for a in window.findChildren(QAction) for k in a.shortcuts()]
    assert len(shortcuts) >= 15  # the toolbar's, the recording's, the study's event keys
    for text, key in shortcuts:
        assert any(key in row.split(", ") for row in rows), f"{text} ({key}) is not listed"
    for key in VIRTUAL_KEYS:  # the input guard's keys, which are no QAction
        assert key_text(QKeySequence(key)) in rows, key
    assert "Ctrl+drag" in rows and "E-stop" in listed.splitlines()[1]  # the E-stop first


def test_a_shortcut_added_later_is_listed_too(qtbot, window):
    action = QAction("Something new", window)
    action.setShortcut(QKeySequence("Ctrl+Shift+K"))
    window.addAction(action)
    try:
        window.controls.toggle_key_help()
        assert "Ctrl+Shift+K\tSomething new" in _listed(window)
    finally:
        window.removeAction(action)
        action.deleteLater()


def test_with_the_help_open_space_still_trips_the_e_stop(qtbot, window):
    assert window.controller.wait_ready(120), window.controller.error
    _press(qtbot, window, Qt.Key.Key_F1)
    qtbot.waitUntil(lambda: window.controls.key_help is not None and window.controls.key_help.isVisible(),
                    timeout=5000)
    assert QApplication.focusWidget() is window.twin_view  # the help took no focus
    qtbot.keyClick(QApplication.focusWidget(), Qt.Key.Key_Space)
    assert estop_latched(window.controller)
    window.reset_estop()
    qtbot.waitUntil(lambda: not estop_latched(window.controller), timeout=10_000)


def test_the_start_hint_points_at_f1_and_fits_the_status_bar(window):
    """Needs main_window.py to show HELP alone (not HELP · KEY_HELP) at start."""
    assert "F1" in HELP
    bar = window.statusBar()
    permanent = sum(w.width() for w in (window.robot_label, window.state_label, window.pipeline_label,
                                        window.renderer_label, window.fps_label))
    assert bar.fontMetrics().horizontalAdvance(HELP) < 1366 - permanent - 40
    assert window.start_message == HELP
