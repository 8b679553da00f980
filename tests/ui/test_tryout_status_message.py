"""Found trying the window on a 1366x768 screen (issue 19 wave, H7): the status bar's messages
were cut to a few words ("E-STOP: eve", "F1 or ? lists every key · E engages · a"), since a
message gets only what the permanent labels leave and the renderer's description took ~470
pixels. While a message shows, the renderer's description gives way; it comes back after."""

from __future__ import annotations

import pytest

from telesim_gui.ui.virtual_keys import HELP
from tests.ui.test_layout import laptop  # noqa: F401 - the fixture: one window on a 1366x768 screen

RENDERER = "Renderer: OpenGL (Mesa llvmpipe), meshes decimated to 20k triangles (of 69k)"  # as the laptop showed
ESTOP = "E-STOP: every output stopped. Ctrl+R resets."
WAIT_MS = 30_000  # generous: a loaded 2-core machine


def _room(window) -> int:
    """The pixels the status bar paints its message in (QStatusBar: from 6 to the first
    visible permanent widget)."""
    bar = window.statusBar()
    permanent = [w for w in (window.recordings.label, window.robot_label) if w.isVisible()]
    return min(w.x() for w in permanent) - 6 if permanent else bar.width() - 18


def _fits(window, text: str) -> bool:
    return window.statusBar().fontMetrics().horizontalAdvance(text) <= _room(window)


@pytest.mark.parametrize("message", [HELP, ESTOP])
def test_a_status_message_is_shown_whole_beside_the_long_renderer_line(laptop, qtbot, message):  # noqa: F811
    qtbot.waitUntil(lambda: laptop.renderer.wait_ready(0) and "starting" not in laptop.renderer_label.text(),
                    timeout=90_000)
    laptop.renderer_label.setText(RENDERER)
    laptop.statusBar().showMessage(message, 60_000)
    qtbot.waitUntil(lambda: _fits(laptop, message), timeout=WAIT_MS)
    assert laptop.renderer_label.toolTip() == RENDERER  # still whole, a hover away
    laptop.statusBar().clearMessage()
    width = laptop.renderer_label.fontMetrics().horizontalAdvance(RENDERER)
    qtbot.waitUntil(lambda: laptop.renderer_label.contentsRect().width() >= width, timeout=WAIT_MS)
