"""The Cameras dock: a live view of each camera of the study (its front and side views), each
labelled with its source, frame rate and dropped frames, and a line to add one by its spec.

Only the newest frame of each camera is painted, from the GUI thread, along with each new frame
of the twin view while the twin view has them (one repaint and one flush to the screen for
both: separate ones cost the 2-core PC frames of the twin view), else on a timer (~30 Hz): the cameras capture on threads of theirs and the dock takes their latest frame,
which never waits, so a slow or stalled camera never slows the window, and a window busy
elsewhere skips frames rather than queueing them (they count as dropped). Cameras open and close
on threads of their own (core/devices/camera/camera_set.py). Nothing is painted while the dock
is hidden or behind another tab.

The cameras are the window's, not the robot's: the dock stays through a robot switch, and the
specs it holds are remembered in the app's settings (AppSettings.cameras).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (
    QDockWidget,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.devices.camera.camera_set import CameraSet
from telesim_gui.ui.camera_tile import CameraTile

PAINT_MS = 33  # ~30 Hz: as fast as the cameras a study uses
ALONG_S = 0.1  # the twin view took a frame this recently: paint with its frames, not on the timer
STATUS_MS = 250
TOGGLE_KEY = "K"
SPEC_FORMS = (
    "A camera spec:\n"
    "  camera:0  —  a local camera by index (/dev/video0)\n"
    "  camera:/dev/video2  —  … by its device node\n"
    "  camera:name=C920  —  … by (part of) its name\n"
    "  camera:rtsp://HOST/PATH  —  an RTSP stream\n"
    "  camera:http://HOST:PORT/PATH  —  an MJPEG stream over HTTP (the URL taken whole)\n"
    "  camera:file=PATH  —  a video file, looped: the simulated camera\n"
    "A local camera takes options: camera:0?width=1280&height=720&fps=30&exposure=100\n"
    "(docs/cameras.md)")


class CameraPanel(QWidget):
    """The dock's contents: the add line, a message, and one tile per camera."""

    def __init__(self, cameras: CameraSet | None = None, on_changed: Callable[[list[str]], None] | None = None,
                 parent=None):
        super().__init__(parent)
        self.setObjectName("camera-panel")
        self.cameras = cameras if cameras is not None else CameraSet()
        self.on_changed = on_changed
        self.tiles: dict[str, CameraTile] = {}
        self.spec_edit = QLineEdit()
        self.spec_edit.setObjectName("camera-spec")
        self.spec_edit.setPlaceholderText("camera:0, camera:file=PATH, camera:http://…")
        self.spec_edit.setToolTip(SPEC_FORMS)
        self.spec_edit.returnPressed.connect(self.add_typed)
        self.add_button = QPushButton("Add")
        self.add_button.setToolTip("Open the camera the spec names\n\n" + SPEC_FORMS)
        self.add_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.add_button.clicked.connect(self.add_typed)
        self.message = QLabel()
        self.message.setObjectName("camera-message")
        self.message.setWordWrap(True)
        self.message.setVisible(False)
        row = QHBoxLayout()
        row.addWidget(self.spec_edit, 1)
        row.addWidget(self.add_button)
        self.tile_box = QVBoxLayout()
        self.empty = QLabel("No camera: type a spec above (its tooltip lists them) and press Add.")
        self.empty.setWordWrap(True)
        box = QVBoxLayout(self)
        box.addLayout(row)
        box.addWidget(self.message)
        box.addWidget(self.empty)
        box.addLayout(self.tile_box, 1)
        self._paint_timer = _timer(self, PAINT_MS, self._paint_on_timer)
        self._along_at = -math.inf  # when paint_along() last ran (monotonic)
        self._status_timer = _timer(self, STATUS_MS, self.show_status)

    # --- which cameras ------------------------------------------------------------------------
    def open(self, specs: Iterable[str]) -> list[str]:
        """Open `specs` (the settings', the command line's); their problems are shown together."""
        problems = self.cameras.open(specs)
        self._show_problems(problems)
        self._changed()
        return problems

    def add(self, spec: str) -> str | None:
        problem = self.cameras.add(spec)
        self._show_problems([problem] if problem else [])
        if problem is None:
            self._changed()
        return problem

    def add_typed(self) -> None:
        if self.add(self.spec_edit.text()) is None:
            self.spec_edit.clear()
            # Done typing: the field lets go of the keyboard. While a text field has it, Space
            # types a space instead of tripping the E-stop and E, G and the arrows edit the text
            # (ui/input_guard_filter.py): after adding a camera, the experimenter's next E typed
            # "e" into the spec instead of engaging. A spec refused stays, to be corrected.
            self.spec_edit.clearFocus()

    def remove(self, spec: str) -> None:
        if self.cameras.remove(spec):
            self._changed()

    def swap(self, old: str, new: str) -> str | None:
        problem = self.cameras.swap(old, new)
        self._show_problems([problem] if problem else [])
        if problem is None:
            self._changed()
        return problem

    def retry(self, spec: str) -> None:
        self.cameras.reopen(spec)
        self.show_status()

    def close_cameras(self) -> None:
        self._paint_timer.stop()
        self._status_timer.stop()
        self.cameras.close()

    # --- showing ------------------------------------------------------------------------------
    def paint_newest(self) -> None:
        """Each tile gets its camera's newest frame (painted at the next paint), or loses its
        picture at once when the camera has none (lost, closed): the reason follows at the next
        status poll."""
        for spec, tile in self.tiles.items():
            frame = self.cameras.latest(spec)
            if frame is not None:
                tile.picture.show_frame(frame)
            elif tile.picture.frame is not None:
                tile.picture.show_message("no picture")

    def paint_along(self) -> None:
        """The twin view took a frame: paint the newest pictures in the same repaint."""
        if self._paint_timer.isActive():  # (shown: hidden, nothing is painted)
            self._along_at = time.monotonic()
            self.paint_newest()

    def _paint_on_timer(self) -> None:
        if time.monotonic() - self._along_at > ALONG_S:  # the twin view is still or gone
            self.paint_newest()

    def show_status(self) -> None:
        for spec, tile in self.tiles.items():
            report = self.cameras.report(spec)
            if report is not None:
                tile.show_report(report)

    def showEvent(self, event) -> None:
        super().showEvent(event)
        self._paint_timer.start()
        self._status_timer.start()
        self.show_status()

    def hideEvent(self, event) -> None:
        super().hideEvent(event)  # behind another tab or closed: nobody sees it, nothing is painted
        self._paint_timer.stop()
        self._status_timer.stop()

    def _changed(self) -> None:
        specs = self.cameras.specs
        for spec in [s for s in self.tiles if s not in specs]:
            tile = self.tiles.pop(spec)
            self.tile_box.removeWidget(tile)
            tile.deleteLater()
        for spec in specs:
            if spec not in self.tiles:
                tile = CameraTile(spec)
                tile.remove_asked.connect(self.remove)
                tile.retry_asked.connect(self.retry)
                self.tiles[spec] = tile
            self.tile_box.removeWidget(self.tiles[spec])
        self.tiles = {spec: self.tiles[spec] for spec in specs}
        for tile in self.tiles.values():  # in the set's order: a swapped camera keeps its place
            self.tile_box.addWidget(tile, 1)
        self.empty.setVisible(not specs)
        self.show_status()
        if self.on_changed is not None:
            self.on_changed(specs)

    def _show_problems(self, problems: list[str]) -> None:
        self.message.setText("\n".join(problems))
        self.message.setVisible(bool(problems))


class CameraDock(QDockWidget):
    """The dock in the window's right column, tabbed with Safety and Study; hidden while no
    camera is configured. K (or the docks' right-click menu) shows or hides it."""

    def __init__(self, window, specs: Iterable[str] = ()):
        super().__init__("Cameras", window)
        self.setObjectName("dock-cameras")  # saveState() finds docks by name
        self.window_ = window
        self.panel = CameraPanel(on_changed=self._remember)
        self.setWidget(self.panel)
        window.twin_view.frame_taken.connect(self.panel.paint_along)
        window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self)
        beside = window.docks.docks.get("study") or window.docks.docks.get("safety")
        if beside is not None:
            window.tabifyDockWidget(beside, self)
        window.docks.docks["safety"].raise_()  # safety first; the cameras are one tab away
        self.toggle_action = _toggle_action(window, self.toggle)
        specs = list(specs)
        self.setVisible(bool(specs))
        self.problems = self.panel.open(specs)

    @property
    def cameras(self) -> CameraSet:
        return self.panel.cameras

    def toggle(self) -> None:
        """On screen: hide it; hidden or behind another tab: bring it to the front."""
        if self.isVisible() and not self.visibleRegion().isEmpty():
            self.hide()
        else:
            self.show()
            self.raise_()

    def _remember(self, specs: list[str]) -> None:
        self.window_.settings.cameras = list(specs)  # saved with the window's settings

    def close_cameras(self) -> None:
        self.panel.close_cameras()


def _timer(owner, ms: int, slot) -> QTimer:
    timer = QTimer(owner)
    timer.setInterval(ms)
    timer.timeout.connect(slot)
    return timer


def _toggle_action(window, slot) -> QAction:
    action = QAction("Cameras", window)
    action.setShortcut(QKeySequence(TOGGLE_KEY))
    action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
    action.setToolTip(f"Show or hide the camera views ({TOGGLE_KEY})")
    action.triggered.connect(slot)
    window.addAction(action)  # its key works wherever the focus is in the window
    return action
