"""The file camera (`camera:file=PATH`, the simulated camera) on videos written by the test: the
pictures are the file's, in its order, in RGB, looped, paced at the file's own rate; a reader
slower than the camera sees drops counted as defined; a file that vanishes is an error that
heals when it is back."""

from __future__ import annotations

import time

import pytest

from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.testing.conformance import wait_until
from tests.devices.test_camera_media import FPS, marker, reads_as_rgb, write_video

pytest.importorskip("cv2")

WAIT_S = 20.0  # a limit on loaded machines, never a speed claim
FRAMES = 20  # two thirds of a second at 30 fps: a loop is quick to see


@pytest.fixture
def video(tmp_path):
    return write_video(tmp_path / "task.avi", FRAMES, first=100)


def open_camera(spec: str):
    return registry.open_driver("camera", spec, DriverContext(None))


def distinct_frames(camera, wanted: int, every: float = 0.002) -> list:
    seen = []

    def more() -> bool:
        frame = camera.latest()
        if frame is not None and (not seen or frame is not seen[-1]):
            seen.append(frame)
        return len(seen) >= wanted

    assert wait_until(more, WAIT_S, every=every), f"{len(seen)} frames of {wanted}: {camera.status()}"
    return seen


def test_the_pictures_are_the_files_in_its_order_and_in_rgb(video):
    camera = open_camera(f"camera:file={video}")
    assert camera.simulated and camera.status().simulated
    with camera:
        frames = distinct_frames(camera, 2 * FRAMES + 5)
        status = camera.status()
    # The connection's n-th frame is the file's n-th picture, the file played again and again:
    # nothing skipped, nothing repeated, whichever frames this reader happened to take.
    assert [marker(f.image) for f in frames] == [100 + (f.seq - 1) % FRAMES for f in frames]
    assert frames[-1].seq > FRAMES and status.counts.get("loops", 0) >= 1, status
    assert all(reads_as_rgb(f.image) for f in frames), "frames must be RGB"
    assert all(f.image.shape == (480, 640, 3) for f in frames)


def test_it_plays_at_the_files_rate_not_as_fast_as_it_decodes(video):
    # An upper bound only, which load can never break (a busy machine only plays slower):
    # decoding alone gives this file at hundreds of frames/s here.
    camera = open_camera(f"camera:file={video}")
    start = time.monotonic()  # before connect(): no frame can be earlier
    with camera:
        distinct_frames(camera, 1)
        time.sleep(1.0)
        captured = camera.status().captured
        elapsed = time.monotonic() - start
    assert captured <= elapsed * FPS + 2, f"{captured} frames in {elapsed:.2f} s of a {FPS:g} fps file"


def test_dropped_counts_the_frames_nobody_took(video):
    taken = []

    def take_slowly() -> bool:  # a reader at ~10 Hz of a 30 fps camera, until it missed some
        frame = camera.latest()
        if frame is not None and (not taken or frame is not taken[-1]):
            taken.append(frame)
        return bool(taken) and taken[-1].seq - len(taken) >= 3

    with open_camera(f"camera:file={video}") as camera:
        assert wait_until(take_slowly, WAIT_S, every=0.1), camera.status()
        status = camera.status()
    newest = taken[-1]
    # Every frame before the newest that this (only) reader did not take was dropped: no more,
    # no less, and counted on the frame itself.
    assert newest.dropped == newest.seq - len(taken), [(f.seq, f.dropped) for f in taken]
    assert status.dropped >= newest.dropped and status.captured >= newest.seq, status


def test_a_file_that_vanishes_is_an_error_until_it_is_back(video, tmp_path):
    with open_camera(f"camera:file={video}") as camera:
        distinct_frames(camera, 1)
        video.unlink()  # at its end the camera opens it again, and it is not there
        lost = wait_until(lambda: camera.status().state == "error", WAIT_S)
        status = camera.status()
        assert lost, status
        assert "no such file" in status.last_error and "reconnecting" in status.last_error, status
        assert camera.latest() is None, "a lost camera hands out no picture"
        write_video(video, FRAMES, first=500)  # the file comes back, with other pictures
        back = wait_until(lambda: (f := camera.latest()) is not None and marker(f.image) >= 500, WAIT_S)
        assert back, camera.status()
        status = camera.status()
        assert status.state == "connected" and status.counts.get("reconnects", 0) >= 1, status


def test_closed_and_connected_again_it_plays_from_the_start(video):
    camera = open_camera(f"camera:file={video}")
    with camera:
        distinct_frames(camera, FRAMES // 2 + 3)
    assert camera.latest() is None and camera.status().state == "disconnected"
    with camera:
        frames = distinct_frames(camera, 3)
    assert [marker(f.image) for f in frames] == [100 + (f.seq - 1) % FRAMES for f in frames]
