"""`telesim-gui bench-record`: a session recorded as a study phase records it, cameras included,
and what that costs the loop and what it gives the replay.

The real pipeline runs the `figure8` script at its rate for `seconds`, recording to an MCAP file
through the session's recorder (its own writer process), with N simulated 640x480 cameras at
`fps` (video files made on the spot, core/devices/camera/simulated_video.py, played by the
`camera:file=` driver in the cameras' own process and fed to the writer as JPEG). Reported: the
pipeline's rate and cycle p50/p99 meanwhile, its watchdog trips, every channel's received /
written / dropped, each camera's pictures taken / sent / dropped by its feed and written /
dropped by the writer, the file's bytes per minute, then the replay's open and seek times for
that file (core/recording/replay_figures.py). `load`: busy processes per core beside it all.

Nothing here is graded: the figures are printed as measured, and the exit status only says
whether anything was dropped (docs/bench-json.md).
"""

from __future__ import annotations

import tempfile
import time
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from telesim_gui.core.bench.load import busy_load, load_average
from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.camera.simulated_video import write_simulated_video
from telesim_gui.core.recording.camera_channel import is_camera_topic
from telesim_gui.core.recording.replay_figures import measure_replay
from telesim_gui.core.rig.build import give_clock, open_rig
from telesim_gui.core.rig.plan import RigPlan

CLOCK_WAIT_S = 5.0  # for the loop's first cycle, so the cameras' pictures get the session's clock


def _pct(values: np.ndarray, q: float) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


def _cameras(folder: Path, n: int) -> tuple[tuple[str, str], ...]:
    return tuple((f"cam{i}", f"camera:file={write_simulated_video(folder / f'camera{i}.avi', 60 * i)}")
                 for i in range(n))


def _run(loaded: LoadedProfile, plan: RigPlan, seconds: float) -> dict:
    """The session itself: the rig opened, the loop run for `seconds`, everything closed."""
    with ExitStack() as stack:
        rig = open_rig(loaded, plan, stack, release=lambda _cmd: None)
        runner = rig.runner
        runner.start()
        deadline = time.monotonic() + CLOCK_WAIT_S
        while not give_clock(rig) and time.monotonic() < deadline:
            time.sleep(0.005)
        end = runner.started_at + seconds if runner.started_at is not None else time.monotonic() + seconds
        while time.monotonic() < end and runner.error is None:
            time.sleep(min(0.1, max(end - time.monotonic(), 0.0)))
        runner.stop()
        watchdog = getattr(rig.pipeline, "watchdog", None)
        trips = int(getattr(watchdog, "trips", 0) or 0)
        cameras = rig.cameras
    # The stack has closed: the feed stopped first, then the recording with its summary.
    cycle = np.array(runner.cycle_s) * 1e6
    out = {"rate_hz": runner.rate_hz, "scheduling": runner.scheduling, "error": runner.error,
           "cycle_us": {"p50": _pct(cycle, 50), "p99": _pct(cycle, 99),
                        "max": float(cycle.max()) if len(cycle) else None},
           "watchdog_trips": trips}
    out["channels"] = {topic: {"received": c.received, "written": c.written, "dropped": c.dropped}
                       for topic, c in rig.recorder.counts().items() if c.received and not is_camera_topic(topic)}
    written = rig.recorder.camera_counts()  # both recorders give it (RecorderFigures)
    feeds = cameras.statuses() if cameras is not None else {}
    out["cameras"] = {label: {"taken": s.taken, "sent": s.sent, "skipped": s.skipped, "dropped": s.dropped,
                              "written": written[label].written if label in written else 0,
                              "writer_dropped": written[label].dropped if label in written else 0,
                              "state": s.state, "message": s.message}
                      for label, s in feeds.items()}
    out["recording_error"] = rig.recorder.error
    out["writer_priority"] = getattr(rig.recorder, "writer_priority", "") or "in-process"
    return out


def bench_record(loaded: LoadedProfile, cameras: int = 2, seconds: float = 60.0, rate_hz: float = 500.0,
                 fps: float = 30.0, quality: int = 80, load: int = 0, out: Path | None = None,
                 seeks: int = 200, progress=None) -> dict:
    """The figures of one recorded session (see the module's docstring)."""
    say = progress or (lambda _text: None)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = out or folder / "bench-record.mcap"
        say(f"making {cameras} simulated camera video(s)")
        plan = RigPlan(rate_hz=rate_hz, source="script:figure8", output=None, gripper=None, record=path,
                       record_metadata={"robot": loaded.label, "source": "bench-record script:figure8"},
                       cameras=_cameras(folder, cameras), camera_fps=fps, camera_quality=quality)
        with busy_load(load) as busy:
            say(f"recording {seconds:g} s at {rate_hz:g} Hz with {cameras} camera(s)")
            result = {"robot": loaded.label, "seconds": seconds, "cameras_asked": cameras, "fps": fps,
                      "quality": quality, "load_per_core": load, "load_processes": busy}
            result.update(_run(loaded, plan, seconds))
            result["load_average"] = load_average()
        size = path.stat().st_size
        result["file_bytes"] = size
        result["bytes_per_minute"] = size * 60.0 / seconds
        say("opening it for replay, then seeking")
        result["replay"] = measure_replay(path, seeks=seeks)
        result["replay_cold"] = measure_replay(path, seeks=max(seeks // 4, 10), cold=True)
    result["dropped"] = (sum(c["dropped"] for c in result["channels"].values())
                         + sum(c["dropped"] + c["writer_dropped"] for c in result["cameras"].values()))
    return result


def format_record_bench(r: dict) -> str:
    cyc = r["cycle_us"]
    lines = [f"{r['robot']}: {r['seconds']:g} s recorded, {r['cameras_asked']} camera(s) at {r['fps']:g} fps, "
             f"JPEG {r['quality']}" + (f", {r['load_processes']} busy processes beside it "
                                      f"(load average {r['load_average']})" if r["load_processes"] else ""),
             f"  pipeline {r['rate_hz']:.1f} Hz, cycle p50/p99/max {cyc['p50']:.0f}/{cyc['p99']:.0f}/{cyc['max']:.0f} µs, "
             f"watchdog trips {r['watchdog_trips']} ({r['scheduling']}); writer: {r['writer_priority']}"]
    for topic, c in r["channels"].items():
        lines.append(f"  {topic:28} received {c['received']:8d}  written {c['written']:8d}  dropped {c['dropped']}")
    for label, c in r["cameras"].items():
        lines.append(f"  camera {label:21} taken {c['taken']:6d}  sent {c['sent']:6d}  written {c['written']:6d}  "
                     f"dropped {c['dropped'] + c['writer_dropped']}  ({c['state']}"
                     + (f": {c['message']}" if c["message"] else "") + ")")
    rp, cold = r["replay"], r["replay_cold"]
    lines += [f"  file {r['file_bytes'] / 1e6:.1f} MB, {r['bytes_per_minute'] / 1e6:.1f} MB a minute",
              f"  replay: opens in {rp['open_s']:.2f} s ({cold['open_s']:.2f} s from the disk), seeks p50/p99 "
              f"{rp['seek_p50_ms']:.1f}/{rp['seek_p99_ms']:.1f} ms over {rp['seeks']} seeks",
              f"  dropped in all: {r['dropped']}" + (f"; recording failed: {r['recording_error']}"
                                                     if r["recording_error"] else "")]
    return "\n".join(lines)
