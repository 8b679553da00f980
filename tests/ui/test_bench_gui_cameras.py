"""bench-gui --cameras counts each camera's pictures in the file itself (its summary), so a
picture lost after the feed is a drop too (ui/bench_gui_cameras.py); the window's run is
tests/ui/test_recording_cameras.py's (the same Record button's path)."""

from __future__ import annotations

import pytest

from telesim_gui.core.recording.camera_channel import CameraImage, camera_topic
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.ui.bench_gui_cameras import format_cameras, written_per_camera


def test_the_pictures_written_are_counted_from_the_files_summary(tmp_path):
    path = tmp_path / "counted.mcap"
    with SessionRecorder(path) as recorder:
        for k in range(7):
            recorder.record(camera_topic("cam0"), k / 30, CameraImage("cam0", b"jpeg", "jpeg", k + 1, 8, 8))
        for k in range(3):
            recorder.record(camera_topic("cam1"), k / 30, CameraImage("cam1", b"jpeg", "jpeg", k + 1, 8, 8))
    assert written_per_camera(str(path), ["cam0", "cam1", "cam2"]) == {"cam0": 7, "cam1": 3, "cam2": 0}


def test_an_unfinished_file_is_said(tmp_path):
    path = tmp_path / "cut.mcap"
    with SessionRecorder(path) as recorder:
        recorder.record(camera_topic("cam0"), 0.0, CameraImage("cam0", b"jpeg", "jpeg", 1, 8, 8))
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(Exception, match="cut.mcap"):
        written_per_camera(str(path), ["cam0"])


def test_each_cameras_recording_is_a_line():
    figures = {"count": 1, "size": [640, 480], "fps": 30.0, "painted_fps": [29.5], "captured_fps": [30.0],
               "display_dropped": [3], "dropped": 0,
               "recorded": {"cam0": {"taken": 1800, "sent": 1800, "skipped": 0, "written": 1800, "dropped": 0,
                                     "state": "stopped"}}}
    lines = format_cameras(figures)
    assert lines[1] == "  recorded cam0: taken 1800, written 1800, dropped 0 (0 over the rate cap; feed stopped)"
