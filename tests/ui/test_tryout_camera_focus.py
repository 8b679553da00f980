"""Found trying the window (issue 19 wave, H7): after adding a camera in the Cameras dock the spec
field kept the keyboard, so the experimenter's next E, G and arrows typed "ggee" into it (the arm
neither engaged nor gripped) and Space typed a space rather than tripping the E-stop. A camera
added, the field lets go of the keyboard; a refused spec keeps it, to be corrected."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

from telesim_gui.ui.camera_dock import CameraPanel
from tests.devices.test_camera_media import write_video
from tests.ui.study.conftest import activate

pytest.importorskip("cv2")

WAIT_MS = 20_000  # a limit on loaded machines, never a speed claim


@pytest.fixture
def panel(qtbot):
    made = CameraPanel()
    made.resize(420, 600)
    activate(qtbot, made)
    yield made
    made.close_cameras()


def test_the_spec_field_lets_go_of_the_keyboard_once_its_camera_is_added(qtbot, panel, tmp_path):
    video = write_video(tmp_path / "front.avi", frames=10)
    panel.spec_edit.setFocus()
    qtbot.waitUntil(panel.spec_edit.hasFocus, timeout=WAIT_MS)
    qtbot.keyClicks(panel.spec_edit, f"camera:file={video}")
    qtbot.keyClick(panel.spec_edit, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: len(panel.tiles) == 1, timeout=WAIT_MS)
    assert panel.spec_edit.text() == ""
    assert not panel.spec_edit.hasFocus(), "the next E or Space would go into the spec field"


def test_a_refused_spec_keeps_the_field_and_its_focus_to_be_corrected(qtbot, panel):
    panel.spec_edit.setFocus()
    qtbot.waitUntil(panel.spec_edit.hasFocus, timeout=WAIT_MS)
    qtbot.keyClicks(panel.spec_edit, "camera:name=")
    qtbot.keyClick(panel.spec_edit, Qt.Key.Key_Return)
    assert panel.spec_edit.text() == "camera:name=" and panel.spec_edit.hasFocus()
    assert panel.message.isVisibleTo(panel)
