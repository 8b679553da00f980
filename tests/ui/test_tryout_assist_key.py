"""Found trying the window under Xvfb (issue 19 wave, H7): a held A let go 25 times a second.

X11 repeats a held key as release-press pairs; Qt marks a pair as auto-repeat only if the press
has already arrived when it reads the release, and on a busy machine most pairs came unmarked.
Each unmarked release ended the twin's approach ("the assist input was let go") and armed a new
one. The guard now takes a release only once no press has followed it."""

from __future__ import annotations

from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import QApplication, QWidget

from telesim_gui.ui.input_guard_filter import RELEASE_SETTLE_MS, InputGuard

WAIT_MS = 10_000  # generous: a loaded 2-core machine


def _send(widget, kind, auto=False):
    QApplication.sendEvent(widget, QKeyEvent(kind, Qt.Key.Key_A, Qt.KeyboardModifier.NoModifier, "a", auto))


def _guarded(qtbot):
    window = QWidget()
    qtbot.addWidget(window)
    held: list[bool] = []
    guard = InputGuard(window, lambda: None, lambda _key: None, held.append)
    return window, guard, held


def test_an_unmarked_auto_repeat_pair_keeps_the_assist_input_held(qtbot):
    window, guard, held = _guarded(qtbot)
    _send(window, QEvent.Type.KeyPress)
    assert held == [True]
    for _ in range(5):  # X11's auto-repeat, as Qt delivered it: neither event marked
        _send(window, QEvent.Type.KeyRelease)
        _send(window, QEvent.Type.KeyPress)
    qtbot.wait(3 * RELEASE_SETTLE_MS)
    assert held == [True] and guard.assist_held  # never let go: the key was down throughout
    _send(window, QEvent.Type.KeyRelease)  # the operator lets go
    qtbot.waitUntil(lambda: held == [True, False], timeout=WAIT_MS)
    assert not guard.assist_held
    _send(window, QEvent.Type.KeyPress)  # and a fresh press is a fresh press
    assert held == [True, False, True]


def test_losing_the_keyboard_lets_go_at_once_even_with_a_release_waiting(qtbot):
    window, guard, held = _guarded(qtbot)
    _send(window, QEvent.Type.KeyPress)
    _send(window, QEvent.Type.KeyRelease)
    QApplication.sendEvent(window, QEvent(QEvent.Type.WindowDeactivate))
    assert held == [True, False] and not guard.assist_held
    qtbot.wait(3 * RELEASE_SETTLE_MS)
    assert held == [True, False]  # the waiting release does not fire a second time
