"""The Cameras dock's cameras go into the window's recordings: the Record button's file holds a
foxglove.CompressedImage channel per camera whose pictures are the cameras' own (their frame
numbers read back through JPEG), in time order on the session's clock; a study's protocol
brings its named cameras into the dock, and its phases record them under those names."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.recording.camera_channel import camera_channels, read_camera_frames
from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.reader import Recording
from telesim_gui.ui.recording_cameras import recording_labels
from tests.devices.test_camera_media import marker, write_video
from tests.ui.windows import window_in_own_folders

cv2 = pytest.importorskip("cv2")
WAIT_MS = 60_000  # a limit on a loaded machine, never a speed claim


def test_labels_are_the_protocols_names_else_cam_numbers_in_the_docks_order():
    assert recording_labels(["a", "b", "c"], {"b": "front"}) == {"a": "cam0", "b": "front", "c": "cam1"}
    assert recording_labels(["a", "b"], {"b": "cam0"}) == {"a": "cam1", "b": "cam0"}  # never two of one name
    assert recording_labels([], {}) == {}


def _frames(path):
    return [(topic, t, image) for topic, t, image in read_camera_frames(path)]


def test_the_record_button_records_the_docks_cameras_and_a_stop_loses_none(qtbot, qapp, tmp_path_factory, tmp_path):
    """One window for three things: the dock's cameras recorded with their own pictures, a camera
    that is not open said so (and recorded from when it comes, so no channel yet), and the Stop
    pressed while the cameras run: every picture the feed took is in the file, none dropped."""
    front = f"camera:file={write_video(tmp_path / 'front.avi', 60)}"
    side = f"camera:file={write_video(tmp_path / 'side.avi', 60, first=1000)}"
    gone = f"camera:file={tmp_path / 'nope.avi'}"
    with window_in_own_folders(tmp_path_factory, devices={"camera": [front, side, gone]}) as (win, base):
        qtbot.waitUntil(lambda: win.controller is not None and win.controller.pid is not None, timeout=WAIT_MS)
        qtbot.waitUntil(lambda: all(win.camera_dock.cameras.latest(s) is not None for s in (front, side)),
                        timeout=WAIT_MS)
        path = base / "with-cameras.mcap"
        assert win.recordings.control.start(path)
        cameras = win.recordings.cameras
        qtbot.waitUntil(lambda: cameras.feed is not None, timeout=WAIT_MS)
        assert "no picture yet from camera cam2" in cameras.problem
        assert "cam2" in win.statusBar().currentMessage()
        qtbot.waitUntil(lambda: all(s.sent >= 45 for label, s in cameras.feed.status().items() if label != "cam2"),
                        timeout=WAIT_MS)
        feed = cameras.feed
        win.recordings.control.stop()  # while the cameras run
        qtbot.waitUntil(lambda: cameras.feed is None and feed.ended, timeout=WAIT_MS)
        qtbot.waitUntil(lambda: Recording(path, {COMMAND}).complete or _complete(path), timeout=WAIT_MS)
    channels = camera_channels(path)
    assert set(channels) == {"/camera/cam0/compressed", "/camera/cam1/compressed"}
    frames = _frames(path)
    status = feed.status()
    for label, first in (("cam0", 0), ("cam1", 1000)):
        mine = [(t, image) for tp, t, image in frames if tp == f"/camera/{label}/compressed"]
        assert status[label].dropped == 0 and len(mine) == status[label].taken >= 45, status[label]
        times = np.array([t for t, _ in mine])
        assert np.all(np.diff(times) > 0), "in capture order, on the session's clock"
        commands = [r.t for r in Recording(path, {COMMAND})]
        assert commands[0] - 1.0 < times[0] and times[-1] < commands[-1] + 1.0, "on the commands' time axis"
        numbers = [marker(cv2.cvtColor(cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR),
                                       cv2.COLOR_BGR2RGB)) for _, image in mine]
        # The file camera loops over its 60 pictures: every one read back is one of this camera's.
        assert all(first <= n < first + 60 for n in numbers), numbers[:10]
        assert len(set(numbers)) > 30


def _complete(path) -> bool:
    recording = Recording(path, {COMMAND})
    for _ in recording:
        pass
    return recording.complete


def test_a_study_brings_its_named_cameras_and_its_phase_records_them_by_name(qtbot, qapp, tmp_path_factory, tmp_path):
    from tests.ui.study.conftest import begin, write_protocol

    front = f"camera:file={write_video(tmp_path / 'front.avi', 30)}"
    protocol = write_protocol(tmp_path / "filmed.yaml", training_s=0, conditions=[
        {"name": "A", "robot": "ur3_t42", "controller": "keyboard"}],
        cameras=[{"name": "front", "spec": front}], camera_recording={"fps": 10, "quality": 60})
    with window_in_own_folders(tmp_path_factory) as (win, _base):
        qtbot.waitUntil(lambda: win.controller is not None and win.controller.pid is not None, timeout=WAIT_MS)
        win.study_link.mode.open(str(protocol), tmp_path / "study")
        begin(win.study_link.mode)
        assert front in win.camera_dock.cameras.specs  # the protocol's camera, opened in the dock
        qtbot.waitUntil(lambda: win.camera_dock.cameras.latest(front) is not None, timeout=WAIT_MS)
        win.study_link.panel.start()
        cameras = win.recordings.cameras
        qtbot.waitUntil(lambda: cameras.feed is not None, timeout=WAIT_MS)
        assert cameras.feed.labels == ["front"]
        qtbot.waitUntil(lambda: cameras.feed.status()["front"].sent >= 30, timeout=WAIT_MS)
        path = win.recordings.control.path
        win.study_link.panel.stop()
        qtbot.waitUntil(lambda: win.recordings.control.path == "", timeout=WAIT_MS)
        qtbot.waitUntil(lambda: _complete(path), timeout=WAIT_MS)
    channels = camera_channels(path)
    assert list(channels) == ["/camera/front/compressed"]
    assert channels["/camera/front/compressed"].get("quality") == "60"
    times = [t for _, t, _ in _frames(path)][5:]  # past the cap's start-up burst of two
    assert len(times) >= 25
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert rate < 12, f"the protocol's 10 fps cap holds ({rate:.1f} fps; the camera gives 30)"
