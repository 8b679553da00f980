"""One real window on a real X server (Xvfb): the app starts, the twin is drawn, the screenshot
grabbed from the X server shows the scene, and nothing is left running afterwards."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.xvfb


def _spawned_children() -> set[int]:
    """Processes started by multiprocessing's spawn method (the renderer is one)."""
    pids = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmd = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            if b"multiprocessing.spawn" in cmd or b"spawn_main" in cmd:
                pids.add(int(entry.name))
    return pids


@pytest.fixture
def xvfb():
    binary = shutil.which("Xvfb")
    if binary is None:
        if os.environ.get("CI"):
            pytest.fail("Xvfb is not installed; .ci/run installs Debian's xvfb")
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen([binary, "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        display = fh.readline().strip()
    assert display, "Xvfb did not report a display number"
    yield f":{display}"
    proc.terminate()
    proc.wait(10)


def _load_png(path: Path) -> np.ndarray:
    from PySide6.QtGui import QImage

    image = QImage(str(path)).convertToFormat(QImage.Format.Format_RGB888)
    assert not image.isNull()
    bits = np.frombuffer(image.constBits(), dtype=np.uint8)
    return bits.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 3].reshape(
        image.height(), image.width(), 3).copy()


def test_real_window_under_xvfb_shows_the_twin(xvfb, tmp_path):
    shot = tmp_path / "window.png"
    before = _spawned_children()
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    result = subprocess.run([sys.executable, "-m", "telesim_gui", "--screenshot", str(shot)], env=env,
                            capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert "renderer: " in result.stdout
    rgb = _load_png(shot).astype(int)
    h, w, _ = rgb.shape
    assert w >= 800 and h >= 600  # the whole window, from the X server
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # The scene, as the twin colours it: the wooden table top and the red, green and blue cubes.
    wood = (r > 90) & (r - g > 15) & (g - b > 15) & (r < 230)
    red = (r > 140) & (g < 70) & (b < 70)
    green = (g > 100) & (r < 80) & (b < 80)
    blue = (b > 130) & (r < 80) & (g < 110)
    # The twin view shares the window with the docks: the table is a few per cent of it.
    assert wood.mean() > 0.015, f"table covers only {wood.mean():.1%} of the window"
    for name, mask in (("red", red), ("green", green), ("blue", blue)):
        assert mask.sum() > 30, f"no {name} cube in the screenshot"
    # Closing the window took the renderer process with it.
    deadline = time.monotonic() + 10
    while _spawned_children() - before and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not (_spawned_children() - before)
