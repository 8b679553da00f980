"""One real window on a real X server (Xvfb), on a laptop's 1366×768 screen and a 1920×1080 one:
the app starts, the whole window fits the screen with its status bar in sight, the twin is drawn
filling its area, the screenshot grabbed from the X server shows the scene, and nothing is left
running afterwards."""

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


def _spawned_children(tag: str) -> set[int]:
    """Processes started by multiprocessing's spawn method (the renderer is one) that carry this
    test's tag in their environment: other tests running beside this one spawn processes too."""
    pids = set()
    marker = f"TELESIM_TEST_TAG={tag}".encode()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmd = (entry / "cmdline").read_bytes()
                if b"multiprocessing.spawn" not in cmd and b"spawn_main" not in cmd:
                    continue
                if marker in (entry / "environ").read_bytes().split(b"\0"):
                    pids.add(int(entry.name))
            except OSError:
                continue
    return pids


SCREENS = [(1366, 768), (1920, 1080)]


@pytest.fixture(params=SCREENS, ids=lambda size: f"{size[0]}x{size[1]}")
def xvfb(request):
    binary = shutil.which("Xvfb")
    if binary is None:
        if os.environ.get("CI"):
            pytest.fail("Xvfb is not installed; .ci/run installs Debian's xvfb")
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen([binary, "-displayfd", str(write), "-screen", "0", "{}x{}x24".format(*request.param), "-nolisten", "tcp"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        display = fh.readline().strip()
    assert display, "Xvfb did not report a display number"
    yield f":{display}", request.param
    proc.terminate()
    proc.wait(10)


def _load_png(path: Path) -> np.ndarray:
    from PySide6.QtGui import QImage

    image = QImage(str(path)).convertToFormat(QImage.Format.Format_RGB888)
    assert not image.isNull()
    bits = np.frombuffer(image.constBits(), dtype=np.uint8)
    return bits.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 3].reshape(
        image.height(), image.width(), 3).copy()


def _status_bar_at_the_bottom(rgb: np.ndarray) -> bool:
    """The screenshot's bottom rows are the status bar: the window's light grey with dark text,
    not the black the X server gives for what lies past the screen's edge, nor a dark plot."""
    strip = rgb[-14:-4].astype(int)  # inside the bar, clear of the window's lowest pixel rows
    light = (strip.min(axis=2) > 180).mean()
    text = (strip.max(axis=2) < 90).mean()
    return light > 0.6 and text > 0.005


def _letterbox_rows(rgb: np.ndarray) -> int:
    """The longest run of rows down the middle of the window that are the twin view's empty
    background (32, 34, 38): the bars of a letterboxed picture."""
    w = rgb.shape[1]
    band = rgb[:, int(w * 0.45):int(w * 0.55)].astype(int)
    empty = (np.abs(band - (32, 34, 38)).max(axis=2) <= 3).mean(axis=1) > 0.9
    longest = run = 0
    for row_empty in empty:
        run = run + 1 if row_empty else 0
        longest = max(longest, run)
    return longest


def test_real_window_under_xvfb_shows_the_twin(xvfb, tmp_path):
    display, (screen_w, screen_h) = xvfb
    shot = tmp_path / "window.png"
    tag = f"{os.getpid()}-{time.monotonic_ns()}"
    env = dict(os.environ, DISPLAY=display, QT_QPA_PLATFORM="xcb", TELESIM_TEST_TAG=tag)
    result = subprocess.run([sys.executable, "-m", "telesim_gui", "--screenshot", str(shot)], env=env,
                            capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert "renderer: " in result.stdout
    rgb = _load_png(shot).astype(int)
    h, w, _ = rgb.shape
    # The whole window, from the X server: inside the screen, and using most of it.
    assert w <= screen_w and h <= screen_h, f"a {w}x{h} window on a {screen_w}x{screen_h} screen"
    assert w >= 0.85 * screen_w and h >= 0.85 * screen_h, f"a {w}x{h} window on a {screen_w}x{screen_h} screen"
    assert _status_bar_at_the_bottom(rgb), "the screenshot's bottom rows are not the status bar"
    assert _letterbox_rows(rgb) < 4, "the twin view is letterboxed"
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # The scene, as the twin colours it: the wooden table top and the red, green and blue cubes.
    wood = (r > 90) & (r - g > 15) & (g - b > 15) & (r < 230)
    red = (r > 140) & (g < 70) & (b < 70)
    green = (g > 100) & (r < 80) & (b < 80)
    blue = (b > 130) & (r < 80) & (g < 110)
    # The twin view shares the window with the docks: the table is a few per cent of it.
    assert wood.mean() > 0.015, f"table covers only {wood.mean():.1%} of the window"
    # Two of the three cubes at least: on a first start the "Getting started" card lies over a
    # corner of the view, and on a laptop's screen it can hide one cube.
    seen = [name for name, mask in (("red", red), ("green", green), ("blue", blue)) if mask.sum() > 30]
    assert len(seen) >= 2, f"only the {seen} cubes in the screenshot"
    # Closing the window took the renderer process with it.
    deadline = time.monotonic() + 10
    while _spawned_children(tag) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _spawned_children(tag)
