"""A renderer that dies or stalls does not leave a picture that looks live: Liveness tells a
stall from a still scene, and the window greys the view with the reason, says so in the status
bar, starts a new renderer and shows its frames."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from telesim_gui.render import camera
from telesim_gui.render.camera import orbit
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui.renderer_health import Liveness
from tests.ui.windows import window_in_own_folders


def _until(condition, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def _resume(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):  # the renderer was replaced (killed): fine
        os.kill(pid, signal.SIGCONT)


def _gone(pid: int) -> bool:
    """No such process, or a zombie only (its parent has not reaped it yet)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[1].split()[0] == "Z"
    except (FileNotFoundError, IndexError):
        return True


def test_a_still_scene_is_not_a_stall_and_a_change_that_waits_is():
    with RendererProcess("ur3_t42", 160, 120, prefer="tiny", on_change_only=True) as r:
        live = Liveness(r, stall_s=1.0)
        assert r.wait_ready(120), r.error
        ticket = r.set_camera(orbit(r.camera(), 10, 0))
        assert r.wait_frame(ticket, timeout=30) is not None
        assert _until(lambda: live.state() == "running" and live.stalled_for() == 0.0, 5)  # drawn: nothing waits
        os.kill(r.pid, signal.SIGSTOP)  # the process hangs (as a GL driver deadlock would)
        try:
            assert not _until(lambda: live.state() != "running", 1.5)  # nothing sent: nothing to draw
            r.set_camera(orbit(r.camera(), 10, 0))  # the scene changes; no frame can show it
            assert _until(lambda: live.state() == "stalled", 10), live.stalled_for()
            assert live.stalled_for() > 1.0 and live.reason().startswith("The renderer stalled: no new frame")
        finally:
            _resume(r.pid)
        # Running again, it draws the change and is no longer stalled.
        assert _until(lambda: live.state() == "running", 30)
        r.stop(at_once=True)
        assert not r.is_alive()


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    """One window for the module (each costs seconds to start); each test leaves it drawing."""
    with window_in_own_folders(tmp_path_factory, offer_recovery=False) as (win, base):
        win.show()
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    win = shared_window
    qtbot.waitUntil(lambda: win.renderer.wait_ready(0) and win.twin_view.painted_frames > 0
                    and not win.twin_view.greyed, timeout=120_000)
    return win


def _chroma(widget) -> float:
    """How colourful the widget looks on screen (mean max-min channel): a greyed picture is not."""
    image = widget.grab().toImage()
    rgb = np.array([[image.pixelColor(x, y).getRgb()[:3] for x in range(0, image.width(), 6)]
                    for y in range(0, image.height(), 6)], dtype=float)
    return float((rgb.max(axis=2) - rgb.min(axis=2)).mean())


def _restarted(win, old_pid: int, painted: int) -> bool:
    return (win.renderer.pid != old_pid and win.renderer.wait_ready(0) and not win.twin_view.greyed
            and win.twin_view.painted_frames > painted and win.renderer_label.text().startswith("Renderer: ")
            and "restart" not in win.renderer_label.text())


def test_a_killed_renderer_is_shown_greyed_and_restarted(qtbot, window):
    old_pid, restarts = window.renderer.pid, window.renderer_watch.restarts
    live = _chroma(window.twin_view)
    os.kill(old_pid, signal.SIGKILL)
    qtbot.waitUntil(lambda: window.twin_view.greyed, timeout=10_000)
    assert _chroma(window.twin_view) < live / 2  # the last picture, drawn greyed
    reason = window.twin_view.faults["renderer"]
    assert reason.startswith("The renderer stopped: the renderer process exited unexpectedly (exit code -9)")
    assert "restarting" in window.renderer_label.text()  # the status bar no longer names a live renderer
    assert "does not follow the robot" in window.statusBar().currentMessage()
    assert window.fps_label.text() == ""
    painted = window.twin_view.painted_frames
    qtbot.waitUntil(lambda: _restarted(window, old_pid, painted), timeout=120_000)
    assert window.renderer_watch.restarts == restarts + 1
    # The new renderer follows the window: a new view is drawn.
    before = window.twin_view.painted_frames
    window.view_box.setCurrentText("birds-eye" if window.view_box.currentText() != "birds-eye" else "front")
    qtbot.waitUntil(lambda: window.twin_view.painted_frames > before, timeout=30_000)


def _all_drawn(win) -> bool:
    sent, shown, _ = win.renderer.drawn()
    return shown >= sent


def test_a_stalled_renderer_is_shown_greyed_and_replaced(qtbot, window):
    old_pid = window.renderer.pid
    qtbot.waitUntil(lambda: _all_drawn(window), timeout=30_000)  # a still scene: every change drawn
    os.kill(old_pid, signal.SIGSTOP)
    try:
        qtbot.wait(3500)  # longer than STALL_S
        assert not window.twin_view.greyed  # a still scene: nothing to draw, so no stall
        preset = camera.preset(window.session.profile, "birds-eye", 640 / 480)
        window.twin_view.set_view(orbit(preset, 25, 0))  # the operator turns the view: nothing comes
        qtbot.waitUntil(lambda: window.twin_view.greyed, timeout=30_000)
        assert window.twin_view.faults["renderer"].startswith("The renderer stalled: no new frame for")
        painted = window.twin_view.painted_frames
        qtbot.waitUntil(lambda: _restarted(window, old_pid, painted), timeout=120_000)
    finally:
        _resume(old_pid)
    qtbot.waitUntil(lambda: _gone(old_pid), timeout=10_000)  # the stalled process was ended, not left behind
