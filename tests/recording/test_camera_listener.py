"""No picture lost between a camera's capture and the recording (core/devices/camera/camera.py's
frame listener, core/recording/camera_feed.py), and none lost when the recording ends while the
cameras run (camera_sink.py's end). Real cameras on the driver base, a real writer process on
its loopback socket, the file read back.

The camera here gives its pictures in bursts, several at once then a pause — as a camera whose
capture thread was not run for a while catches up from its driver's buffers. A reader that asks
for the newest frame sees only the last of each burst however often it asks; the listener sees
each one. The pictures are synthetic (numbered, 64x48: small, so the test is fast), made by a
FrameReader on the driver model like any camera driver's, a stand-in for a device."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from telesim_gui.core.devices.camera.camera import Camera
from telesim_gui.core.recording.camera_channel import camera_topic, read_camera_frames
from telesim_gui.core.recording.camera_feed import CameraFeed
from telesim_gui.core.recording.recorder_process import RecorderProcess
from telesim_gui.testing.conformance import wait_until

pytest.importorskip("cv2")

WAIT_S = 30.0  # a limit on a loaded machine, never a speed claim
BURST_OF, PAUSE_S = 4, 0.03  # four pictures at once, then a pause: ~130 pictures a second


class _BurstReader:
    period = None  # read() itself waits, as a device's does
    notes = ()

    def __init__(self, stop: threading.Event) -> None:
        self.n, self.stop = 0, stop

    def read(self) -> np.ndarray:
        if self.n and self.n % BURST_OF == 0:
            self.stop.wait(PAUSE_S)
        self.n += 1
        return np.full((48, 64, 3), self.n % 256, np.uint8)

    def release(self) -> None:
        pass


class BurstCamera(Camera):
    """A stand-in camera whose pictures come BURST_OF at a time (see the module's docstring)."""

    SCHEME, TITLE, SIMULATED = "burst", "Bursts of synthetic pictures (a test stand-in)", True

    def __init__(self) -> None:
        super().__init__("burst")
        self.stop = threading.Event()

    def _open(self, count):
        return _BurstReader(self.stop)

    def close(self) -> None:
        self.stop.set()
        super().close()


def test_the_listener_sees_every_frame_the_newest_frame_does_not():
    camera = BurstCamera()
    seen: list[int] = []
    camera.add_frame_listener(lambda seq, t, image: seen.append(seq))
    polled: set[int] = set()
    camera.connect()
    try:
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # as often as Python can ask
            frame = camera.latest()
            if frame is not None:
                polled.add(frame.seq)
        assert wait_until(lambda: len(seen) >= 40, WAIT_S)
    finally:
        camera.close()
    assert seen == list(range(1, len(seen) + 1)), "every frame, in order, on the capture thread"
    assert len(polled) < len(seen), "polling the newest frame misses pictures of a burst"


def test_a_listener_that_fails_is_counted_and_the_capture_goes_on():
    camera = BurstCamera()
    kept: list[int] = []

    def broken(seq, t, image):
        raise RuntimeError("a broken listener")

    camera.add_frame_listener(broken)
    camera.add_frame_listener(lambda seq, t, image: kept.append(seq))
    camera.connect()
    try:
        assert wait_until(lambda: len(kept) >= 10, WAIT_S)
        camera.remove_frame_listener(broken)
        errors = camera.status().counts["listener errors"]
        assert errors >= 10
        n = len(kept)
        assert wait_until(lambda: len(kept) >= n + 10, WAIT_S)
        assert camera.status().counts["listener errors"] <= errors + 1, "removed: no more calls"
    finally:
        camera.close()
    assert camera.status().state == "disconnected"


def _recorded_seqs(path, label: str) -> list[int]:
    return [image.seq for _, _, image in read_camera_frames(path, camera_topic(label))]


def test_every_picture_of_a_burst_is_recorded(tmp_path):
    path = tmp_path / "bursts.mcap"
    recorder = RecorderProcess(path, t0_monotonic=time.monotonic())
    camera = BurstCamera()
    camera.connect()
    try:
        feed = CameraFeed({"cam0": camera}, recorder.camera_sink, fps=1000)  # the cap lets bursts through
        assert wait_until(lambda: feed.status()["cam0"].sent >= 60, WAIT_S), feed.status()
        feed.stop()
    finally:
        camera.close()
    recorder.close()
    status = feed.status()["cam0"]
    seqs = _recorded_seqs(path, "cam0")
    assert status.dropped == 0 and status.skipped == 0, status
    assert len(seqs) == status.taken == status.sent, (len(seqs), status)
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "no gap: every burst whole"
    assert recorder.camera_counts()["cam0"].dropped == 0


def test_a_recording_that_ends_while_the_cameras_run_keeps_every_picture_taken(tmp_path):
    """The window's Stop, a phase's end: the recording closes first, the feed is not told. The
    writer tells it, reads what it still sends, and only then ends the file."""
    path = tmp_path / "stopped.mcap"
    recorder = RecorderProcess(path, t0_monotonic=time.monotonic())
    camera = BurstCamera()
    camera.connect()
    try:
        feed = CameraFeed({"cam0": camera}, recorder.camera_sink, fps=1000)
        assert wait_until(lambda: feed.status()["cam0"].sent >= 30, WAIT_S)
        recorder.close()
        assert wait_until(lambda: feed.ended, WAIT_S), feed.status()
        status = feed.status()["cam0"]
        assert status.state == "ended" and "recording ended" in status.message, status
        assert camera.latest() is not None, "the camera itself runs on"
        feed.stop()  # afterwards too: nothing to do, no error
    finally:
        camera.close()
    assert recorder.error is None
    seqs = _recorded_seqs(path, "cam0")
    assert status.dropped == 0, status
    assert len(seqs) == status.taken == status.sent, (len(seqs), status)
    assert recorder.camera_counts()["cam0"].dropped == 0


def test_the_writer_reads_a_feeder_to_its_end_before_it_ends_the_file(tmp_path):
    """The end's protocol on the socket itself: the recording closes, the writer closes its side;
    a feeder that reads that end of file still sends what it has, then closes its own side —
    and those pictures are in the file."""
    import socket

    import cv2

    from telesim_gui.core.recording.camera_sink import frame_message, hello

    path = tmp_path / "end.mcap"
    recorder = RecorderProcess(path, t0_monotonic=time.monotonic() - 1.0)
    sink = recorder.camera_sink
    picture = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))[1].tobytes()
    with socket.create_connection((sink.host, sink.port)) as feeder:
        feeder.sendall(hello(sink) + frame_message("cam0", time.monotonic(), 1, 8, 8, picture))
        assert wait_until(lambda: "cam0" in recorder.camera_counts(), WAIT_S)
        closing = threading.Thread(target=recorder.close, daemon=True)
        closing.start()
        feeder.settimeout(WAIT_S)
        assert feeder.recv(1) == b"", "the writer says the recording ends: its side closed"
        for seq in (2, 3, 4):  # what this feeder had still taken
            feeder.sendall(frame_message("cam0", time.monotonic(), seq, 8, 8, picture))
        feeder.shutdown(socket.SHUT_WR)
        closing.join(WAIT_S)
    assert not closing.is_alive() and recorder.error is None
    assert _recorded_seqs(path, "cam0") == [1, 2, 3, 4]
    assert recorder.camera_counts()["cam0"].dropped == 0
