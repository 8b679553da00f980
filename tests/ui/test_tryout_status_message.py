"""Found trying the window on a 1366x768 screen (issue 19 wave, H7): the status bar's messages
were cut to a few words ("E-STOP: eve", "F1 or ? lists every key · E engages · a"), since a
message gets only what the permanent labels leave and the renderer's description took ~470
pixels. While a message shows, the renderer's description gives way; it comes back after."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QRect

from telesim_gui.ui import window_geometry
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.virtual_keys import HELP

LAPTOP = QRect(0, 0, 1366, 768)
RENDERER = "Renderer: OpenGL (Mesa llvmpipe), meshes decimated to 20k triangles (of 69k)"  # as the laptop showed
ESTOP = "E-STOP: every output stopped. Ctrl+R resets."
WAIT_MS = 30_000  # generous: a loaded 2-core machine


@pytest.fixture(scope="module")
def laptop(qapp, tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        for name in ("CACHE", "CONFIG", "DATA"):
            mp.setenv(f"TELESIM_{name}_DIR", str(tmp_path_factory.mktemp(name.lower())))
        mp.setattr(window_geometry, "available_geometry", lambda _window: QRect(LAPTOP))
        win = MainWindow(robot="ur3_t42", remember=False)
        win.show()
        yield win
        win.close()


def _room(window) -> int:
    """The pixels the status bar paints its message in (QStatusBar: from 6 to the first
    visible permanent widget)."""
    bar = window.statusBar()
    permanent = [w for w in (window.recordings.label, window.robot_label) if w.isVisible()]
    return min(w.x() for w in permanent) - 6 if permanent else bar.width() - 18


def _fits(window, text: str) -> bool:
    return window.statusBar().fontMetrics().horizontalAdvance(text) <= _room(window)


@pytest.mark.parametrize("message", [HELP, ESTOP])
def test_a_status_message_is_shown_whole_beside_the_long_renderer_line(laptop, qtbot, message):
    qtbot.waitUntil(lambda: laptop.renderer.wait_ready(0) and "starting" not in laptop.renderer_label.text(),
                    timeout=90_000)
    laptop.renderer_label.setText(RENDERER)
    laptop.statusBar().showMessage(message, 60_000)
    qtbot.waitUntil(lambda: _fits(laptop, message), timeout=WAIT_MS)
    assert laptop.renderer_label.toolTip() == RENDERER  # still whole, a hover away
    laptop.statusBar().clearMessage()
    width = laptop.renderer_label.fontMetrics().horizontalAdvance(RENDERER)
    qtbot.waitUntil(lambda: laptop.renderer_label.contentsRect().width() >= width, timeout=WAIT_MS)
