"""The Cameras dock in the main window: the command line's --camera opens it, tabbed in the right
column behind Safety; K brings it forward and it paints there, inside a 1366x768 laptop's
window with every line readable; its cameras are remembered in the settings and open again in
the next window; a --camera that names no camera stops the command with one line."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import pytest
from PySide6.QtCore import QPoint, QRect, Qt
from PySide6.QtWidgets import QWidget

from telesim_gui.cli import main
from telesim_gui.core.app_settings import AppSettings
from telesim_gui.ui import window_geometry
from telesim_gui.ui.camera_tile import SpecLabel
from telesim_gui.ui.main_window import MainWindow
from tests.conftest import REPO
from tests.devices.test_camera_media import write_video
from tests.ui.test_layout import LAPTOP, _unreadable

pytest.importorskip("cv2")

WAIT_MS = 30_000  # a limit on loaded machines, never a speed claim


def capturing(name_part: str) -> bool:
    return any(t.name.startswith("camera ") and name_part in t.name for t in threading.enumerate())


def painting(qtbot, dock, spec: str) -> None:
    tile = dock.panel.tiles[spec]
    start = tile.picture.painted_frames
    qtbot.waitUntil(lambda: tile.picture.painted_frames >= start + 3, timeout=WAIT_MS)


def test_command_line_cameras_are_tabbed_behind_safety_and_k_brings_them_forward(qtbot, monkeypatch, tmp_path):
    front = f"camera:file={write_video(tmp_path / 'front.avi', 30)}"
    side = f"camera:file={write_video(tmp_path / 'side.avi', 30, first=500)}"
    monkeypatch.setattr(window_geometry, "available_geometry", lambda _window: QRect(LAPTOP))
    win = MainWindow(robot="ur3_t42", remember=False, devices={"camera": [front, side]})
    qtbot.addWidget(win)
    win.show()
    dock = win.camera_dock
    try:
        qtbot.waitUntil(lambda: win.controller is not None and win.controller.pid is not None, timeout=WAIT_MS)
        assert dock.cameras.specs == [front, side]
        assert dock.isVisible() and dock in win.tabifiedDockWidgets(win.docks.docks["safety"])
        assert dock.visibleRegion().isEmpty(), "Safety stays in front; the cameras are one tab away"
        assert dock.panel.tiles[front].picture.painted_frames == 0, "a dock behind a tab paints nothing"

        dock.toggle_action.trigger()  # K
        qtbot.waitUntil(lambda: not dock.visibleRegion().isEmpty(), timeout=5_000)
        painting(qtbot, dock, front)
        painting(qtbot, dock, side)
        assert LAPTOP.contains(win.frameGeometry())
        assert win.rect().contains(QRect(dock.mapTo(win, QPoint(0, 0)), dock.size())), "the dock sticks out"
        assert win.twin_view.width() >= 480 and win.twin_view.height() >= 360, "the twin view stays the largest"
        qtbot.waitUntil(lambda: all(" fps · " in t.line_text for t in dock.panel.tiles.values()), timeout=WAIT_MS)
        # A spec gives way, elided with its whole line in the tooltip; everything else is whole.
        unreadable = [f"{type(w).__name__} {w.objectName()!r}: {why}" for w in dock.findChildren(QWidget)
                      if w.isVisible() and not isinstance(w, SpecLabel) and (why := _unreadable(w, dock))]
        assert not unreadable, "\n".join(unreadable)
        for tile in dock.panel.tiles.values():
            label = tile.spec_label
            assert label.toolTip() == tile.line_text and label.text() in tile.line_text
            assert label.fontMetrics().horizontalAdvance(label.shown_text()) <= label.contentsRect().width()
            assert label.shown_text().endswith(".avi"), "the file's name stays in sight"
        for tile in dock.panel.tiles.values():
            assert tile.picture.height() >= 120, "each picture keeps room to be seen"

        dock.toggle_action.trigger()  # K again: gone
        assert not dock.isVisible()
    finally:
        win.close()
    qtbot.waitUntil(lambda: not capturing("front.avi") and not capturing("side.avi"), timeout=WAIT_MS)


def test_the_cameras_are_remembered_and_open_again_in_the_next_window(qtbot, tmp_path):
    spec = f"camera:file={write_video(tmp_path / 'side.avi', 30, first=70)}"
    first = MainWindow(robot="nosuchrobot", remember=True, offer_recovery=False)  # no pipeline: quicker
    qtbot.addWidget(first)
    first.show()
    assert not first.camera_dock.isVisible(), "nothing configured: the dock starts hidden"
    qtbot.waitExposed(first)
    first.windowHandle().requestActivate()
    qtbot.waitUntil(first.isActiveWindow, timeout=5000)
    qtbot.keyClick(first.problems_view, Qt.Key.Key_K)  # the dock's key (no robot: the problems are shown)
    assert first.camera_dock.isVisible()
    edit = first.camera_dock.panel.spec_edit
    edit.setFocus()
    qtbot.keyClicks(edit, "k")  # typed into the spec, not taken as the dock's key
    assert edit.text() == "k" and first.camera_dock.isVisible()
    edit.setText(spec)
    qtbot.mouseClick(first.camera_dock.panel.add_button, Qt.MouseButton.LeftButton)
    painting(qtbot, first.camera_dock, spec)
    first.close()
    assert AppSettings.load()[0].cameras == [spec]

    again = MainWindow(robot="nosuchrobot", remember=True, offer_recovery=False)
    qtbot.addWidget(again)
    again.show()
    try:
        assert again.camera_dock.cameras.specs == [spec]
        # Where it was left, in front: the window's remembered layout has the dock too.
        qtbot.waitUntil(lambda: not again.camera_dock.visibleRegion().isEmpty(), timeout=5_000)
        painting(qtbot, again.camera_dock, spec)
        qtbot.mouseClick(again.camera_dock.panel.tiles[spec].remove_button, Qt.MouseButton.LeftButton)
    finally:
        again.close()
    assert AppSettings.load()[0].cameras == []

    AppSettings(cameras=[spec]).save()  # --camera opens its cameras in place of the remembered ones
    other = f"camera:file={write_video(tmp_path / 'front.avi', 10)}"
    given = MainWindow(robot="nosuchrobot", remember=True, offer_recovery=False, devices={"camera": [other]})
    qtbot.addWidget(given)
    try:
        assert given.camera_dock.cameras.specs == [other]
    finally:
        given.close()


@pytest.mark.parametrize("args, said", [
    (["--camera", "camera:name="], "--camera: camera:name=: the name is empty"),
    (["--camera", "webcam:0"], "--camera: 'webcam:0' is not a camera this build has"),
    (["--camera", "camera:0", "--camera", "camera:0"], "--camera: camera:0 given more than once"),
])
def test_a_command_line_camera_that_names_none_stops_the_command_with_one_line(capsys, args, said):
    assert main(args) == 2  # before any window opens
    err = capsys.readouterr().err
    assert err.startswith(said) and err.count("\n") == 1, err


def test_the_window_command_opens_its_cameras_and_remembers_them(tmp_path):
    front = f"camera:file={write_video(tmp_path / 'front.avi', 10)}"
    side = f"camera:file={write_video(tmp_path / 'side.avi', 10)}"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", TELESIM_CONFIG_DIR=str(tmp_path / "config"))
    shown = subprocess.run([sys.executable, "-m", "telesim_gui", "--robot", "nosuchrobot", "--camera", front,
                            "--camera", side, "--quit-after", "3"], capture_output=True, text=True,
                           timeout=120, cwd=REPO, env=env)
    assert shown.returncode == 0, shown.stderr
    saved = (tmp_path / "config" / "settings.json").read_text(encoding="utf-8")
    assert front in saved and side in saved
