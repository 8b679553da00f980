"""The Cameras dock's panel (ui/camera_dock.py) on videos and an MJPEG server the tests make
(tests/devices/test_camera_media.py): it paints the cameras' own pictures, in RGB, at its size
keeping their aspect; each camera's line says its spec, frame rate and dropped frames, or why it
has no picture; a stream that stops shows the error and its return brings the pictures back;
a bad spec is one message; two cameras run side by side; a camera slow to open holds up nothing."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage

from telesim_gui.ui.camera_dock import CameraPanel
from telesim_gui.ui.camera_tile import fitted
from tests.devices.test_camera_media import (
    HEIGHT,
    WIDTH,
    MjpegServer,
    marker,
    reads_as_rgb,
    write_video,
)

cv2 = pytest.importorskip("cv2")

WAIT_MS = 20_000  # a limit on loaded machines, never a speed claim
LINE = re.compile(r"· (\d+\.\d) fps · (\d+) dropped$")


@pytest.fixture
def panel(qtbot):
    changes: list[list[str]] = []
    made = CameraPanel(on_changed=changes.append)
    made.changes = changes
    qtbot.addWidget(made)
    made.resize(420, 720)
    made.show()
    yield made
    made.close_cameras()


def painted(picture) -> np.ndarray:
    """What the picture widget paints, cut to where the frame is drawn and scaled back to the
    camera's 640x480 (so the test media's frame-number blocks can be read from it)."""
    image = picture.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    w, h = image.width(), image.height()
    rows = np.frombuffer(image.constBits(), np.uint8, count=image.sizeInBytes()).reshape(h, image.bytesPerLine())
    pixels = rows[:, :w * 3].reshape(h, w, 3)
    rect = fitted(w, h, WIDTH, HEIGHT).toAlignedRect()
    cut = pixels[rect.top():rect.bottom() + 1, rect.left():rect.right() + 1]
    return cv2.resize(np.ascontiguousarray(cut), (WIDTH, HEIGHT), interpolation=cv2.INTER_LINEAR)


def shown_numbers(qtbot, tile, wanted: int) -> list[int]:
    """Frame numbers read off the painted picture, until `wanted` different ones were seen;
    each is the number of the frame the widget held when it painted."""
    seen: list[int] = []

    def more() -> bool:
        frame = tile.picture.frame
        if frame is not None:
            picture = painted(tile.picture)
            assert reads_as_rgb(picture), "the colours are painted in the wrong order"
            number = marker(picture)
            assert number == marker(tile.picture.frame.image), "the painted picture is not the frame held"
            if number not in seen:
                seen.append(number)
        return len(seen) >= wanted

    qtbot.waitUntil(more, timeout=WAIT_MS)
    return seen


def test_it_paints_the_cameras_pictures_at_its_size_keeping_their_aspect(panel, qtbot, tmp_path):
    spec = f"camera:file={write_video(tmp_path / 'task.avi', 30, first=40)}"
    assert panel.add(spec) is None
    tile = panel.tiles[spec]
    seen = shown_numbers(qtbot, tile, 5)
    assert set(seen) <= set(range(40, 70))
    picture = tile.picture
    rect = fitted(picture.width(), picture.height(), WIDTH, HEIGHT)
    assert rect.width() / rect.height() == pytest.approx(WIDTH / HEIGHT, rel=0.01)
    assert rect.width() == pytest.approx(picture.width(), abs=1) or rect.height() == pytest.approx(picture.height(), abs=1)
    assert picture.painted_frames >= 5
    assert panel.changes[-1] == [spec]


def test_the_line_says_the_frame_rate_and_the_frames_dropped(panel, qtbot, tmp_path):
    # 60 fps against a ~30 Hz paint: about every other frame is replaced before it is taken.
    spec = f"camera:file={write_video(tmp_path / 'fast.avi', 60, fps=60.0)}"
    panel.add(spec)
    tile = panel.tiles[spec]

    def counts():
        match = LINE.search(tile.line_text)
        return (float(match[1]), int(match[2])) if match else None

    qtbot.waitUntil(lambda: (c := counts()) is not None and c[0] > 0 and c[1] > 0, timeout=WAIT_MS)
    assert tile.line_text.startswith(f"{spec} · ")
    fps, dropped = counts()
    assert dropped <= panel.cameras.camera(spec).status().dropped
    assert tile.state_label.text() == f"{fps:.1f} fps · {dropped} dropped", "the numbers are shown whole"
    assert tile.spec_label.text() == spec and tile.spec_label.toolTip() == tile.line_text

    panel.hide()  # nothing paints, nobody takes the frames: they are all dropped
    held = tile.picture.frame
    qtbot.wait(1000)
    assert tile.picture.frame is held, "a hidden dock took frames it cannot show"
    panel.show()
    qtbot.waitUntil(lambda: counts()[1] >= dropped + 30, timeout=WAIT_MS)


def test_a_stream_that_stops_says_why_and_its_return_brings_the_pictures_back(panel, qtbot):
    server = MjpegServer().start()
    try:
        spec = f"camera:{server.url}"
        panel.add(spec)
        tile = panel.tiles[spec]
        shown_numbers(qtbot, tile, 2)

        server.stop()
        qtbot.waitUntil(lambda: "stream stopped" in tile.line_text, timeout=WAIT_MS)
        assert tile.line_text.startswith(f"{spec} · ") and "reconnecting" in tile.line_text
        assert tile.state_label.text() == "lost" and tile.state_label.toolTip() == tile.line_text
        qtbot.waitUntil(lambda: tile.picture.frame is None and "stream stopped" in tile.picture.message,
                        timeout=WAIT_MS)
        assert tile.picture.error, "a lost camera's picture is gone, and says why"
        before = server.next

        server.start()  # on the same port
        assert all(n >= before for n in shown_numbers(qtbot, tile, 2)), "the old picture came back"
        qtbot.waitUntil(lambda: LINE.search(tile.line_text) is not None, timeout=WAIT_MS)
    finally:
        server.stop()


def test_a_bad_spec_is_one_message_and_opens_nothing(panel, qtbot):
    panel.spec_edit.setText("camera:name=")
    qtbot.mouseClick(panel.add_button, Qt.MouseButton.LeftButton)
    assert panel.message.isVisible() and panel.message.text().count("\n") == 0
    assert "the name is empty" in panel.message.text()
    assert panel.tiles == {} and panel.cameras.specs == [] and panel.changes == []
    assert panel.spec_edit.text() == "camera:name=", "the typed spec stays, to be corrected"
    assert "camera:file=PATH" in panel.spec_edit.toolTip() and "camera:http://" in panel.spec_edit.toolTip()


def test_two_cameras_at_once_each_in_its_own_view(panel, qtbot, tmp_path):
    front = f"camera:file={write_video(tmp_path / 'front.avi', 20, first=0)}"
    side = f"camera:file={write_video(tmp_path / 'side.avi', 20, first=3000)}"
    assert panel.open([front, side]) == []
    assert list(panel.tiles) == [front, side]
    assert set(shown_numbers(qtbot, panel.tiles[front], 3)) <= set(range(0, 20))
    assert set(shown_numbers(qtbot, panel.tiles[side], 3)) <= set(range(3000, 3020))
    swapped = f"camera:file={write_video(tmp_path / 'front2.avi', 20, first=6000)}"
    assert panel.swap(front, swapped) is None
    assert list(panel.tiles) == [swapped, side], "the new camera takes the old one's place"
    assert panel.tile_box.indexOf(panel.tiles[swapped]) < panel.tile_box.indexOf(panel.tiles[side])
    assert set(shown_numbers(qtbot, panel.tiles[swapped], 2)) <= set(range(6000, 6020))
    qtbot.mouseClick(panel.tiles[swapped].remove_button, Qt.MouseButton.LeftButton)
    assert list(panel.tiles) == [side] and panel.changes[-1] == [side]


def test_a_camera_slow_to_open_holds_up_neither_the_window_nor_a_running_camera(panel, qtbot, tmp_path):
    # Ten seconds of video: the file camera does not loop meanwhile (a loop opens the file
    # again, and OpenCV lets one camera open at a time: test_camera_set.py's xfail).
    quick = f"camera:file={write_video(tmp_path / 'quick.avi', 300)}"
    panel.add(quick)
    shown_numbers(qtbot, panel.tiles[quick], 2)
    with MjpegServer() as server:
        server.stalled.set()  # it answers and sends nothing: its opening waits for a picture
        slow = f"camera:{server.url}"
        assert panel.add(slow) is None
        assert panel.tiles[slow].line_text == f"{slow} · opening…"
        shown_numbers(qtbot, panel.tiles[quick], 5)  # the window paints on, the running camera too
        assert panel.tiles[slow].state_label.text() == "opening…"
        assert panel.tiles[slow].picture.frame is None
        server.stalled.clear()
        shown_numbers(qtbot, panel.tiles[slow], 1)


def test_a_camera_that_cannot_open_offers_a_retry(panel, qtbot, tmp_path):
    later = tmp_path / "later.avi"
    spec = f"camera:file={later}"
    panel.add(spec)
    tile = panel.tiles[spec]
    qtbot.waitUntil(lambda: tile.retry_button.isVisible(), timeout=WAIT_MS)
    assert "no such file" in tile.line_text and "no such file" in tile.picture.message
    assert tile.state_label.text() == "not open"
    write_video(later, 10, first=900)
    qtbot.mouseClick(tile.retry_button, Qt.MouseButton.LeftButton)
    assert set(shown_numbers(qtbot, tile, 2)) <= set(range(900, 910))
    assert not tile.retry_button.isVisible()


def test_the_tiles_repaint_with_the_twin_views_frames_while_it_has_them(panel, qtbot, tmp_path, monkeypatch):
    """One repaint for the twin view's new frame and the cameras' pictures: the tiles take their
    cameras' newest frames when the twin view takes one, and the dock's own timer paints only
    while the twin view has none (still, or gone)."""
    from telesim_gui.ui import camera_dock

    spec = f"camera:file={write_video(tmp_path / 'along.avi', 30)}"
    panel.add(spec)
    qtbot.waitUntil(lambda: panel.cameras.latest(spec) is not None, timeout=WAIT_MS)
    paints: list[str] = []
    monkeypatch.setattr(panel, "paint_newest", lambda: paints.append("painted"))
    monkeypatch.setattr(camera_dock, "ALONG_S", 3600.0)  # "recently" for as long as the test runs
    for _ in range(3):
        panel.paint_along()
    assert paints == ["painted"] * 3, "each frame of the twin view paints the tiles with it"
    qtbot.wait(5 * camera_dock.PAINT_MS)
    assert len(paints) == 3, "the timer painted between the twin view's frames: two repaints"
    panel._along_at = -float("inf")  # the twin view stopped taking frames
    qtbot.waitUntil(lambda: len(paints) > 3, timeout=WAIT_MS)
    panel.hide()
    before = len(paints)
    panel.paint_along()
    assert len(paints) == before, "a hidden dock paints nothing"
