"""The renderer process: it draws the twin, follows state and camera, and never outlives the app."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.world import TwinState
from telesim_gui.render.camera import PRESETS, preset
from telesim_gui.render.process import RendererProcess

SHM = Path("/dev/shm")


def _gone(pid: int) -> bool:
    """No such process, or only a zombie waiting for a parent (or init) to reap it."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[1].split()[0] == "Z"
    except (FileNotFoundError, IndexError):
        return True


def _wait_until(condition, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def _assert_picture(image: np.ndarray, shape=(480, 640, 3)) -> None:
    assert image.shape == shape and image.dtype == np.uint8
    assert image.std() > 15, "frame is (nearly) flat"
    packed = image.reshape(-1, 3).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
    colours = np.unique(packed)
    assert len(colours) > 50, f"frame has only {len(colours)} colours"


def _difference(a: np.ndarray, b: np.ndarray) -> float:
    """The share of pixels that changed visibly (the arm is a small part of the picture)."""
    return float((np.abs(a.astype(np.int16) - b).max(axis=2) > 24).mean())


@pytest.fixture(scope="module")
def private_dirs(tmp_path_factory):
    # Module-scoped fixtures run before the suite's per-test user folders: set our own, which
    # the spawned child inherits.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TELESIM_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        mp.setenv("TELESIM_CONFIG_DIR", str(tmp_path_factory.mktemp("config")))
        yield


@pytest.fixture(scope="module")
def ur3(private_dirs):
    return load_profile("ur3_t42", deep=False).profile


@pytest.fixture(scope="module")
def renderer(private_dirs):
    r = RendererProcess("ur3_t42", 640, 480)
    r.start()
    assert r.wait_ready(60), r.error
    yield r
    r.stop()


def _arm_state(profile, q) -> TwinState:
    return TwinState(joints=dict(zip(profile.arm.joint_names, q, strict=True)))


# --- the shared renderer (whichever "auto" picks) --------------------------------------------
def test_starts_and_says_which_renderer_draws(renderer):
    assert renderer.renderer in ("gl", "egl", "tiny")
    names = {"gl": "OpenGL (", "egl": "EGL", "tiny": "TinyRenderer"}
    assert renderer.renderer_detail.startswith(names[renderer.renderer])
    assert renderer.error is None
    assert renderer.is_alive() and renderer.pid != os.getpid()


def test_uses_the_opengl_renderer_when_it_starts(renderer):
    import importlib.util

    if importlib.util.find_spec("moderngl") is None:
        pytest.skip("moderngl is not installed")
    assert renderer.renderer == "gl", renderer.renderer_detail


def test_first_frame_is_a_real_picture(renderer):
    seq, image = renderer.latest_frame()
    assert seq >= 1
    _assert_picture(image)


def test_frames_keep_coming_without_a_consumer(renderer):
    seq, _ = renderer.latest_frame()
    assert _wait_until(lambda: renderer.latest_frame(newer_than=seq + 2) is not None, 5)


def test_frame_follows_the_arm(renderer, ur3):
    renderer.set_camera(preset(ur3, "perspective"))
    home = _arm_state(ur3, ur3.arm.home)
    _, at_home = renderer.wait_frame(renderer.set_state(home))
    moved = list(ur3.arm.home)
    moved[0] += 0.9  # shoulder pan
    moved[1] += 0.6  # shoulder lift
    moved[2] += 0.6  # elbow
    _, at_moved = renderer.wait_frame(renderer.set_state(_arm_state(ur3, moved)))
    assert _difference(at_home, at_moved) > 0.004
    _, back = renderer.wait_frame(renderer.set_state(home))
    assert _difference(at_home, back) < 0.1 * _difference(at_home, at_moved)


def test_only_the_newest_state_counts(renderer, ur3):
    renderer.set_camera(preset(ur3, "perspective"))
    home = _arm_state(ur3, ur3.arm.home)
    _, at_home = renderer.wait_frame(renderer.set_state(home))
    q = list(ur3.arm.home)
    for i in range(200):  # a burst far faster than frames are drawn; must not block or queue up
        q[0] = ur3.arm.home[0] + 0.9 * i / 199
        ticket = renderer.set_state(_arm_state(ur3, q))
    start = time.monotonic()
    _, last = renderer.wait_frame(ticket)
    assert time.monotonic() - start < 2.0
    _, again = renderer.wait_frame(renderer.set_state(_arm_state(ur3, q)))
    assert _difference(at_home, again) > 0.004
    assert _difference(last, again) < 0.1 * _difference(at_home, again)


def test_camera_presets_give_different_pictures(renderer, ur3):
    images = {}
    for name in PRESETS:
        _, images[name] = renderer.wait_frame(renderer.set_camera(preset(ur3, name)))
        _assert_picture(images[name])
    for a, b in itertools.combinations(PRESETS, 2):
        assert _difference(images[a], images[b]) > 0.1, f"{a} and {b} look the same"


def test_stats_report_drawing(renderer):
    time.sleep(0.3)
    stats = renderer.stats()
    assert stats["frames"] > 1
    assert 0 < stats["mean_ms"] <= stats["p99_ms"]
    assert stats["fps"] > 0
    assert stats["renderer"] == renderer.renderer and (stats["width"], stats["height"]) == (640, 480)


def test_resize_draws_at_the_new_size_and_frees_the_old_block(renderer, ur3):
    old = renderer.shm_names[0]
    try:
        _, small = renderer.wait_frame(renderer.resize(320, 240))
        _assert_picture(small, (240, 320, 3))
        assert not (SHM / old).exists()
    finally:
        _, image = renderer.wait_frame(renderer.resize(640, 480))
    assert image.shape == (480, 640, 3)


# --- processes of their own ------------------------------------------------------------------
def test_tiny_renderer_draws_and_stop_leaves_nothing_behind(private_dirs):
    r = RendererProcess("ur3_t42", 640, 480, prefer="tiny")
    r.start()
    try:
        assert r.wait_ready(60), r.error
        assert r.renderer == "tiny"
        assert r.renderer_detail == "TinyRenderer (requested)"
        _assert_picture(r.latest_frame()[1])
        pid, blocks = r.pid, r.shm_names
        assert all((SHM / b).exists() for b in blocks)
    finally:
        r.stop()
    assert _gone(pid)
    assert not any((SHM / b).exists() for b in blocks)
    assert not r.is_alive() and r.latest_frame() is None
    r.stop()  # idempotent


def test_falls_back_to_tiny_and_says_why_when_egl_cannot_start(private_dirs, monkeypatch):
    # glvnd's loader finds no EGL vendor with this: the plugin then exits the process it is in.
    monkeypatch.setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent.json")
    with RendererProcess("ur3_t42", 320, 240) as r:
        assert r.wait_ready(60), r.error
        if r.renderer == "egl":
            pytest.skip("EGL could not be made to fail on this machine")
        assert r.renderer == "tiny"
        assert r.renderer_detail.startswith("TinyRenderer (")
        assert "EGL plugin did not load: " in r.renderer_detail
        _assert_picture(r.latest_frame()[1], (240, 320, 3))


def test_requiring_egl_when_it_cannot_start_is_a_clear_error(private_dirs, monkeypatch):
    monkeypatch.setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent.json")
    r = RendererProcess("ur3_t42", 320, 240, prefer="egl")
    r.start()
    try:
        assert not r.wait_ready(60)
        if r.renderer == "egl":
            pytest.skip("EGL could not be made to fail on this machine")
        assert r.error.startswith("renderer failed: RuntimeError: EGL renderer unavailable: ")
    finally:
        r.stop()


def test_on_change_only_draws_only_after_a_command(private_dirs, ur3):
    with RendererProcess("ur3_t42", 160, 120, prefer="tiny", on_change_only=True) as r:
        assert r.wait_ready(60), r.error
        time.sleep(0.5)
        seq = r.latest_frame()[0]
        time.sleep(0.5)
        assert r.latest_frame(newer_than=seq) is None  # idle: nothing new was drawn
        ticket = r.set_camera(preset(ur3, "birds-eye", aspect=160 / 120))
        assert r.wait_frame(ticket) is not None


@pytest.mark.parametrize("ref, expected", [
    ("no_such_robot", "no robot profile of that name"),
    ("broken.yaml", "arm.home"),
])
def test_invalid_profile_gives_one_clear_line(ref, expected, tmp_path, monkeypatch, capfd):
    if ref == "broken.yaml":
        source = Path(__file__).parents[2] / "robots" / "ur3_t42.yaml"
        text = source.read_text().replace("home: [-1.57, -1.57, -1.57, -1.57, 1.57, 2.35]", "home: [0.0]")
        assert "home: [0.0]" in text
        ref = str(tmp_path / "broken.yaml")
        Path(ref).write_text(text)
    r = RendererProcess(ref)
    r.start()
    pid = r.pid
    assert not r.wait_ready(30)
    assert r.error is not None and expected in r.error
    assert r.error.startswith(f"robot profile '{ref}' is invalid: ")
    assert "\n" not in r.error and "Traceback" not in r.error
    assert r.renderer is None
    assert _wait_until(lambda: _gone(pid), 5)
    assert not r.is_alive()
    assert r.shm_names and not any((SHM / b).exists() for b in r.shm_names)
    r.stop()
    assert "Traceback" not in capfd.readouterr().err


PARENT = textwrap.dedent("""
    import sys, time
    from telesim_gui.render.process import RendererProcess
    if __name__ == "__main__":
        r = RendererProcess("ur3_t42", 160, 120, prefer="tiny")
        r.start()
        ok = r.wait_ready(60)
        print(r.pid, r.shm_names[0], ok, flush=True)
        time.sleep(120)
""")


def test_child_exits_when_its_parent_is_killed(private_dirs, tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True, cwd=tmp_path)
    try:
        pid, block, ok = parent.stdout.readline().split()
        pid = int(pid)
        assert ok == "True"
        assert not _gone(pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait(5)
        assert _wait_until(lambda: _gone(pid), 5), f"renderer {pid} outlived its parent"
        # The parent's resource tracker unlinks the block once both are gone.
        assert _wait_until(lambda: not (SHM / block).exists(), 5)
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
