"""The contract of a camera (core/devices/camera/camera.py), as the window and the recorder rely
on it: latest() never waits and gives None or the newest well-formed frame (height x width x 3
uint8 RGB, read-only, a monotonic capture time, a rising sequence number); status() says the
state and counts what it captured and dropped; once closed — from any thread, at once — there is
no frame, and none comes later from a capture thread that was still running."""

from __future__ import annotations

import math
import threading
import time
from typing import ClassVar

import numpy as np

from telesim_gui.core.devices.camera import Camera, CameraFrame, CameraStatus
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.testing.conformance.base import CONNECTED, DISCONNECTED, DriverConformance
from telesim_gui.testing.conformance.waiting import returns_within, wait_until

AFTER_CLOSE_S = 0.3  # how long a closed camera is watched for a late frame: many frame periods


def frame_problems(frame: object, since: float, now: float) -> list[str]:
    """One line per thing wrong with `frame`, taken between `since` and `now` (monotonic)."""
    if not isinstance(frame, CameraFrame):
        return [f"latest() gave a {type(frame).__name__}, not a CameraFrame"]
    image = frame.image
    if not isinstance(image, np.ndarray):
        return [f"image is a {type(image).__name__}, not a numpy array"]
    problems = []
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        problems.append(f"image is {image.shape} {image.dtype}, not height x width x 3 uint8")
    elif min(image.shape[:2]) < 1 or (frame.width, frame.height) != (image.shape[1], image.shape[0]):
        problems.append(f"width x height {frame.width}x{frame.height} for an image of {image.shape}")
    if image.flags.writeable:
        problems.append("image is writeable: every reader shares it, so it must be read-only")
    if not (math.isfinite(frame.t) and since <= frame.t <= now):
        problems.append(f"t {frame.t} is not this process's time.monotonic() of its capture "
                        f"(between {since} and {now})")
    if not (isinstance(frame.seq, int) and frame.seq >= 1):
        problems.append(f"seq {frame.seq!r} is not a count from 1")
    if not (isinstance(frame.dropped, int) and 0 <= frame.dropped < max(frame.seq, 1)):
        problems.append(f"dropped {frame.dropped!r} is not a count below seq {frame.seq}")
    return problems


class CameraConformance(DriverConformance):
    KIND = "camera"
    BASE = Camera
    FRAMES_WANTED: ClassVar[int] = 3  # distinct frames looked at once connected

    def context(self) -> DriverContext:
        """A camera needs nothing of the session (no robot profile, no twin to build)."""
        return DriverContext(profile=None)

    # --- helpers ---

    def connected(self) -> tuple[Camera, float]:
        camera = self.open()
        since = time.monotonic()
        self.connect(camera)
        return camera, since

    def frames(self, camera: Camera, wanted: int) -> list[CameraFrame]:
        """`wanted` distinct frames as latest() gives them, in order."""
        seen: list[CameraFrame] = []

        def newer() -> bool:
            frame = camera.latest()
            if frame is not None and (not seen or frame is not seen[-1]):
                seen.append(frame)
            return len(seen) >= wanted

        assert wait_until(newer, self.WAIT_S, every=0.005), (
            f"{len(seen)} of {wanted} frames within {self.WAIT_S:.0f} s of connect(): {camera.status()}")
        return seen

    # --- the checks ---

    def test_latest_is_none_until_connected(self):
        camera = self.open()
        assert camera.latest() is None
        status = camera.status()
        assert isinstance(status, CameraStatus) and status.state == DISCONNECTED, status
        assert isinstance(camera.simulated, bool) and status.simulated == camera.simulated

    def test_its_frames_are_well_formed_and_in_order(self):
        camera, since = self.connected()
        seen = self.frames(camera, self.FRAMES_WANTED)
        now = time.monotonic()
        for frame in seen:
            problems = frame_problems(frame, since, now)
            assert not problems, f"{type(camera).__name__}: " + "; ".join(problems)
        for before, after in zip(seen, seen[1:], strict=False):
            assert after.seq > before.seq and after.t >= before.t, (before, after)
            assert after.dropped >= before.dropped, "dropped counts down"

    def test_status_counts_what_it_captured(self):
        camera, _ = self.connected()
        newest = self.frames(camera, 2)[-1]
        status = camera.status()
        assert status.state == CONNECTED, status
        assert status.captured >= newest.seq, f"frame {newest.seq} came but status().captured is {status.captured}"
        assert 0 <= status.dropped <= status.captured and status.fps >= 0.0, status
        assert status.width and status.height and status.width > 0 and status.height > 0, status
        assert all(isinstance(k, str) and isinstance(n, int) for k, n in status.counts.items()), status.counts

    def test_a_second_connect_is_harmless(self):
        camera, _ = self.connected()
        first = self.frames(camera, 1)[-1]
        returns_within(camera.connect, self.WAIT_S, "a second connect()")
        assert camera.status().state == CONNECTED, camera.status()
        later = wait_until(lambda: (f := camera.latest()) is not None and f.seq > first.seq, self.WAIT_S)
        assert later, f"no new frame after a second connect(): {camera.status()}"

    def test_after_close_there_is_no_frame_and_none_comes_later(self):
        camera, _ = self.connected()
        self.frames(camera, 1)
        returns_within(camera.close, self.WAIT_S, "close()")
        assert camera.latest() is None, "a closed camera still hands out its last frame"
        time.sleep(AFTER_CLOSE_S)  # a capture thread that outlived close() must not publish
        assert camera.latest() is None, "a frame came after close()"
        assert camera.status().state == DISCONNECTED, camera.status()

    def test_close_from_another_thread_stops_it(self):
        camera, _ = self.connected()
        self.frames(camera, 1)
        closers = [threading.Thread(target=camera.close, name=f"closer {i}") for i in range(2)]
        for closer in closers:  # two at once: the window's and a shutdown's
            closer.start()
        for closer in closers:
            closer.join(self.WAIT_S)
            assert not closer.is_alive(), f"close() from another thread had not returned after {self.WAIT_S:.0f} s"
        assert camera.latest() is None and camera.status().state == DISCONNECTED, camera.status()
        self.connect(camera)  # and it comes back on this one
        self.frames(camera, 1)
