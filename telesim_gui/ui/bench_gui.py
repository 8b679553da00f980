"""`telesim-gui bench-gui`: the real window, the renderer and the pipeline together, measured.

It opens the main window on a profile, drives the pipeline with a built-in script (engaged, so
the twin moves every cycle and the renderer has a new scene to draw all the time), and reports:
painted frames per second, event-loop stall p99/max, the pipeline's rate and cycle p99 while the
GUI runs, resident memory (the app plus its renderer process), and — in the same run, for the
same scene and size — the frame rates the app's renderer and TinyRenderer give with no frame cap.
Before all that it times the window's start, cold (in an empty cache folder) and warm (the same
folder again): to a ready pipeline and to the first painted frame.

With `cameras` (N), the Cameras dock shows N simulated 640x480 30 fps cameras throughout the
measured run and the Record button records them with the session (ui/bench_gui_cameras.py): the
figures say what cameras and a recording cost the window (its painted fps, p50 and the slowest
second) and the loop, and each camera's pictures taken, written to the file and dropped.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PySide6.QtCore import QElapsedTimer, QTimer
from PySide6.QtWidgets import QApplication

from telesim_gui.core.teleop.requests import UseSource
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui import bench_gui_cameras as cams
from telesim_gui.ui.main_window import RENDER_SIZE, MainWindow
from telesim_gui.ui.twin_renderer import renderer_ref

PROBE_MS = 5  # the stall probe's period: a gap beyond it is time the event loop was busy
READY_TIMEOUT_S = 120
COMPARE_SECONDS = 6.0
UNCAPPED_FPS = 1000.0
CACHE_ENV = "TELESIM_CACHE_DIR"  # core/paths.py reads it for user_cache_dir()


def _rss_mb(pid: int | str = "self") -> float:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except (FileNotFoundError, ProcessLookupError, ValueError):
        pass
    return float("nan")


def _cpu_s(pid: int | str = "self") -> float:
    """User + system CPU seconds of a process so far (Linux), for the per-process load."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (FileNotFoundError, ProcessLookupError, ValueError, IndexError):
        return float("nan")


def _spin(app: QApplication, seconds: float, until=None) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        if until is not None and until():
            return True
        time.sleep(0.002)
    return until is None


def _uncapped_fps(ref: str, app: QApplication, window: MainWindow, camera_view, prefer: str) -> dict:
    """A renderer drawing the same moving scene, at the same size and with no frame cap, in place
    of the window's renderer, which the caller has stopped (its markers alone would keep it
    drawing): the twin's states go to this one instead, while the window and the pipeline keep
    running as before — the same load, another renderer.

    Both sides of the comparison are measured this way, one after the other: the window's own
    renderer is capped at 60 fps (no screen shows more), which would cap the ratio too."""
    other = RendererProcess(ref, *RENDER_SIZE, prefer=prefer, max_fps=UNCAPPED_FPS, on_change_only=False)
    other.start()
    session = window.session
    try:
        if not _spin(app, READY_TIMEOUT_S, lambda: other.wait_ready(0) or other.error):
            return {"fps": float("nan"), "mean_ms": float("nan"), "error": f"the {prefer} renderer did not start"}
        if other.error:
            return {"fps": float("nan"), "mean_ms": float("nan"), "error": other.error}
        if camera_view is not None:
            other.set_camera(camera_view)
        session.state_changed.connect(other.set_state)
        _spin(app, 1.0)
        first = other.stats()["frames"]
        start = time.monotonic()
        _spin(app, COMPARE_SECONDS)
        stats = other.stats()
        return {"fps": (stats["frames"] - first) / (time.monotonic() - start), "mean_ms": stats["mean_ms"],
                "renderer": other.renderer_detail}
    finally:
        if session.state_changed.is_connected(other.set_state):
            session.state_changed.disconnect(other.set_state)
        other.stop()


class _StallProbe:
    """A timer every PROBE_MS on the window's event loop: each gap past its period is time the
    loop was busy elsewhere (a paint, a poll) and a key press would have waited."""

    def __init__(self) -> None:
        self.gaps: list[float] = []
        self.clock = QElapsedTimer()
        self.clock.start()
        self.last_ms = self.clock.nsecsElapsed() / 1e6
        self.timer = QTimer()
        self.timer.setInterval(PROBE_MS)
        self.timer.timeout.connect(self._probe)

    def _probe(self) -> None:
        now = self.clock.nsecsElapsed() / 1e6
        self.gaps.append(now - self.last_ms)
        self.last_ms = now

    def stalls_ms(self) -> dict:
        gaps = self.gaps
        stall = np.maximum(np.array(gaps[1:]) - PROBE_MS, 0.0) if len(gaps) > 1 else np.array([0.0])
        return {"p99": float(np.percentile(stall, 99)), "max": float(stall.max())}


def _drive(app: QApplication, window: MainWindow, script: str, say) -> None:
    """Wait for the first painted frame and the pipeline, then drive it from `script`, engaged."""
    if window.controller is None:
        raise RuntimeError("; ".join(window.problems) or "the profile did not open")
    say("waiting for the renderer")
    if not _spin(app, READY_TIMEOUT_S, lambda: window.twin_view.painted_frames > 0 or bool(window.renderer.error)):
        raise RuntimeError(f"no frame was painted within {READY_TIMEOUT_S} s")
    if window.renderer.error:
        raise RuntimeError(window.renderer.error)
    controller = window.controller
    if not controller.wait_ready(READY_TIMEOUT_S):
        raise RuntimeError(controller.error or "the pipeline's process did not start")
    controller.submit(UseSource(f"script:{script}")).wait(READY_TIMEOUT_S)  # headless: may wait
    window.engage_action.trigger()  # as the experimenter would; the script presses its own button too
    _spin(app, 1.5)  # let the arm get going


def _measure(app: QApplication, window: MainWindow, seconds: float, say) -> dict:
    """`seconds` of the running window: frames, stalls, the pipeline's rate, CPU and memory."""
    controller, renderer = window.controller, window.renderer
    probe = _StallProbe()
    say(f"measuring for {seconds:.0f} s")
    painted0, cycles0 = window.twin_view.painted_frames, controller.status().cycles
    rendered0 = renderer.stats()["frames"]
    pids = {"window": "self", "renderer": renderer.pid, "pipeline": controller.pid}
    cpu0 = {name: _cpu_s(pid) for name, pid in pids.items()}
    t0 = time.monotonic()
    probe.timer.start()
    rss_peak = 0.0
    end = t0 + seconds
    each_s: list[float] = []  # the painted fps of each whole second
    while time.monotonic() < end:
        began, painted = time.monotonic(), window.twin_view.painted_frames
        _spin(app, min(1.0, end - time.monotonic()))
        if time.monotonic() - began >= 0.99:
            each_s.append((window.twin_view.painted_frames - painted) / (time.monotonic() - began))
        pipeline_rss = _rss_mb(controller.pid) if controller.pid else 0.0
        rss_peak = max(rss_peak, _rss_mb() + _rss_mb(renderer.pid) + pipeline_rss)
    probe.timer.stop()
    elapsed = time.monotonic() - t0
    status = controller.status()
    cycles = status.cycles - cycles0
    recent = controller.cycle_times(last=cycles)  # the cycles of this run, from the process
    render_stats = renderer.stats()
    return {
        "robot": controller.loaded.label,
        "seconds": elapsed,
        "view": {"width": RENDER_SIZE[0], "height": RENDER_SIZE[1]},
        "renderer": renderer.renderer_detail,
        "painted_fps": (window.twin_view.painted_frames - painted0) / elapsed,
        "painted_fps_p50": float(np.median(each_s)) if each_s else float("nan"),
        "painted_fps_min": float(min(each_s)) if each_s else float("nan"),
        "rendered_fps": (render_stats["frames"] - rendered0) / elapsed,
        "render_ms": {"mean": render_stats["mean_ms"], "p99": render_stats["p99_ms"]},
        "stall_ms": probe.stalls_ms(),
        "pipeline": {"rate_hz": cycles / elapsed,
                     "cycle_p99_ms": float(np.percentile(np.array(recent) * 1000, 99)) if recent else float("nan"),
                     "overruns": status.overruns, "scheduling": status.scheduling},
        "cpu_pct": {name: (_cpu_s(pid) - cpu0[name]) / elapsed * 100 for name, pid in pids.items()},  # of one core
        "rss_mb": {"peak": rss_peak, "app": _rss_mb(), "renderer": _rss_mb(renderer.pid),
                   "pipeline": _rss_mb(controller.pid) if controller.pid else float("nan")},
    }


def _compare_uncapped(app: QApplication, window: MainWindow, say) -> dict:
    """The window's kind of renderer and TinyRenderer, each uncapped on the same scene, in place
    of the window's own renderer (stopped first: its share of the cores goes to the one timed)."""
    view = None
    if window.session is not None:
        from telesim_gui.render import camera

        view = camera.preset(window.session.profile, window.view_box.currentText(), RENDER_SIZE[0] / RENDER_SIZE[1])
    ref = renderer_ref(window.controller.loaded)
    kind = window.renderer.renderer or window.prefer_renderer
    say(f"{window.renderer.renderer_detail}, uncapped, on the same scene")
    window.session.state_changed.disconnect(window.renderer.set_state)
    window.renderer.stop()
    own = _uncapped_fps(ref, app, window, view, kind)
    say("TinyRenderer, uncapped, on the same scene")
    tiny = _uncapped_fps(ref, app, window, view, "tiny")
    speedup = own["fps"] / tiny["fps"] if tiny.get("fps") and own.get("fps") else float("nan")
    return {"uncapped": own, "tiny": tiny, "speedup_vs_tiny": speedup}


@contextlib.contextmanager
def _empty_cache():
    """An empty cache folder for this process and the ones it spawns, removed afterwards: a cold
    start without throwing away the user's own cache. The data folder (where a recording made
    with --cameras goes) is put back afterwards too."""
    saved = {name: os.environ.get(name) for name in (CACHE_ENV, cams.DATA_ENV)}
    folder = tempfile.mkdtemp(prefix="telesim-bench-cache-")
    os.environ[CACHE_ENV] = folder
    try:
        yield Path(folder)
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
        shutil.rmtree(folder, ignore_errors=True)


def _open_timed(app: QApplication, robot: str | None, renderer: str) -> tuple[MainWindow, dict]:
    """A window opened on the profile, and how long it took (s) to a ready pipeline and to the
    first frame painted in the twin view, from just before the window was made."""
    t0 = time.monotonic()
    window = MainWindow(robot=robot, renderer=renderer, remember=False)
    window.show()
    seen: dict[str, float] = {}

    def done() -> bool:
        now = time.monotonic() - t0
        controller = window.controller
        if controller is None:
            return True  # the profile did not open: _drive says why
        if "pipeline_ready" not in seen and controller.pid is not None:
            seen["pipeline_ready"] = now
        if "first_frame" not in seen and window.twin_view.painted_frames > 0:
            seen["first_frame"] = now
        return len(seen) == 2 or bool(controller.error) or bool(window.renderer and window.renderer.error)

    _spin(app, READY_TIMEOUT_S, done)
    nan = float("nan")  # did not get there: _drive says why
    return window, {"pipeline_ready": seen.get("pipeline_ready", nan), "first_frame": seen.get("first_frame", nan)}


def _close(app: QApplication, window: MainWindow) -> None:
    window.close()
    app.processEvents()


def bench_gui(robot: str | None = None, seconds: float = 20.0, renderer: str = "auto", script: str = "figure8",
              progress=None, cameras: int = 0) -> dict:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    say = progress or (lambda _m: None)
    with _empty_cache() as folder:
        say("starting cold (empty cache)")
        window, cold = _open_timed(app, robot, renderer)
        _close(app, window)
        say("starting warm")
        window, warm = _open_timed(app, robot, renderer)
        try:
            _drive(app, window, script, say)
            specs = cams.show_cameras(app, window, cameras, folder, say)
            feed = cams.start_recording(app, window, folder, say) if specs else None
            before = cams.display_counts(window, specs)
            result = _measure(app, window, seconds, say)
            if feed is not None:
                path = cams.stop_recording(app, window, feed, say)
                result["cameras"] = cams.camera_figures(window, specs, before, result["seconds"], feed, path)
            result["startup_s"] = {"cold": cold, "warm": warm}
            result.update(_compare_uncapped(app, window, say))
            return result
        finally:
            _close(app, window)


def format_bench_gui(r: dict) -> str:
    return "\n".join([
        f"{r['robot']}: {r['view']['width']}×{r['view']['height']} view, {r['seconds']:.0f} s, {r['renderer']}",
        f"  painted {r['painted_fps']:5.1f} fps (p50 {r['painted_fps_p50']:.1f}, slowest second "
        f"{r['painted_fps_min']:.1f})   rendered {r['rendered_fps']:5.1f} fps "
        f"(draw {r['render_ms']['mean']:.0f} ms mean, {r['render_ms']['p99']:.0f} ms p99)",
        f"  event-loop stall p99 {r['stall_ms']['p99']:.1f} ms, max {r['stall_ms']['max']:.1f} ms",
        f"  pipeline {r['pipeline']['rate_hz']:.0f} Hz, cycle p99 {r['pipeline']['cycle_p99_ms']:.2f} ms, "
        f"{r['pipeline']['overruns']} overruns, {r['pipeline'].get('scheduling') or 'unknown priority'}",
        f"  memory peak {r['rss_mb']['peak']:.0f} MB (window {r['rss_mb']['app']:.0f} + renderer "
        f"{r['rss_mb']['renderer']:.0f} + pipeline {r['rss_mb']['pipeline']:.0f})",
        f"  CPU (% of one core): window {r['cpu_pct']['window']:.0f}, renderer {r['cpu_pct']['renderer']:.0f}, "
        f"pipeline {r['cpu_pct']['pipeline']:.0f}",
        "  start (s): pipeline ready {cold[pipeline_ready]:.1f} cold, {warm[pipeline_ready]:.1f} warm; "
        "first frame {cold[first_frame]:.1f} cold, {warm[first_frame]:.1f} warm".format(**r["startup_s"]),
        f"  same scene, no frame cap: {r['uncapped'].get('fps', float('nan')):.1f} fps with {r['renderer']}, "
        f"{r['tiny'].get('fps', float('nan')):.1f} fps with TinyRenderer → {r['speedup_vs_tiny']:.1f}×",
        *(cams.format_cameras(r["cameras"]) if "cameras" in r else []),
    ])
