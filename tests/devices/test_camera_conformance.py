"""The conformance suite against the built-in camera, on the camera that needs no device: a
video file written by the test (`camera:file=PATH`, the simulated camera)."""

from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path

import pytest

from telesim_gui.testing.conformance import CameraConformance
from tests.devices.test_camera_media import write_video

pytest.importorskip("cv2")


class TestFileCamera(CameraConformance):
    @contextlib.contextmanager
    def stand_in(self):
        with tempfile.TemporaryDirectory(prefix="camera-") as folder:
            yield write_video(Path(folder) / "numbers.avi", 15)

    def spec(self) -> str:
        return f"camera:file={self.device}"

    def unreachable_spec(self) -> str:
        return f"camera:file={self.device.with_name('absent.avi')}"
