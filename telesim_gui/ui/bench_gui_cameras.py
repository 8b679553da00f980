"""`bench-gui --cameras N`: N simulated cameras in the window's Cameras dock, recorded.

The cameras are 640x480 30 fps video files made for the run, opened in the dock as a person
would, and recorded the way the Record button records (ui/recording_cameras.py): the window's
CameraFeed sends their JPEGs to the recording's writer process while the window, its renderer
and the pipeline run. So the figures say what cameras on and a recording running cost the
window (its painted fps, p50 and the slowest second) and the loop, and whether every picture
reached the file: per camera, taken and dropped by the feed, and written — counted in the file
itself, once the recording is closed (the Record button pressed again), so a picture lost
between the feed and the file counts as a drop too.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from PySide6.QtWidgets import QApplication

from telesim_gui.core.devices.camera.simulated_video import FPS, SIZE, write_simulated_video
from telesim_gui.core.recording.camera_channel import camera_topic

READY_TIMEOUT_S = 120
CLOSE_TIMEOUT_S = 60  # the Stop's answer: the writer finishes the file (a loaded machine: longer)
DATA_ENV = "TELESIM_DATA_DIR"  # core/paths.py: where the Record button writes


def _spin(app: QApplication, seconds: float, until) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        if until():
            return True
        time.sleep(0.002)
    return False


def show_cameras(app: QApplication, window, n: int, folder: Path, say) -> list[str]:
    """N simulated cameras in the window's Cameras dock, in front, each painting."""
    if n <= 0:
        return []
    say(f"opening {n} simulated camera(s) in the Cameras dock")
    try:
        specs = [f"camera:file={write_simulated_video(folder / f'camera{i}.avi', 60 * i)}" for i in range(n)]
    except RuntimeError as exc:
        raise RuntimeError(f"--cameras: {exc}") from None
    dock = window.camera_dock
    problems = dock.panel.open(specs)
    if problems:
        raise RuntimeError("--cameras: " + "; ".join(problems))
    dock.show()
    dock.raise_()
    tiles = [dock.panel.tiles[spec] for spec in specs]
    if not _spin(app, READY_TIMEOUT_S, lambda: all(t.picture.painted_frames > 0 for t in tiles)):
        raise RuntimeError("--cameras: the Cameras dock painted no picture: "
                           + "; ".join(r.line for r in dock.cameras.reports()))
    return specs


def start_recording(app: QApplication, window, folder: Path, say):
    """The Record button pressed, into `folder`; the feed once it runs (every camera feeding)."""
    os.environ[DATA_ENV] = str(folder / "data")  # the button's own folder, under the run's
    say("recording (the Record button), the cameras with it")
    window.recordings.record_action.trigger()
    cameras = window.recordings.cameras

    def feeding() -> bool:
        feed = cameras.feed if cameras is not None else None
        return feed is not None and all(s.state == "feeding" for s in feed.status().values())

    if not _spin(app, READY_TIMEOUT_S, feeding):
        problem = getattr(cameras, "problem", "") or window.statusBar().currentMessage()
        raise RuntimeError(f"--cameras: the recording's camera feed did not start ({problem or 'no answer'})")
    return cameras.feed


def stop_recording(app: QApplication, window, feed, say) -> str:
    """The Record button pressed again; the file's path once the pipeline has closed it and the
    feed has ended."""
    control = window.recordings.control
    path = control.path
    say("stopping the recording")
    window.recordings.record_action.trigger()
    if not _spin(app, CLOSE_TIMEOUT_S, lambda: not control.pending and feed.ended):
        raise RuntimeError("the recording did not close in time")
    return path


def written_per_camera(path: str, labels: list[str]) -> dict[str, int]:
    """Each camera's frames in the file, from its summary's statistics."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception as exc:  # noqa: BLE001 - mcap's own errors for a cut file: one line
        raise RuntimeError(f"{path}: the recording's summary cannot be read ({exc})") from None
    if summary is None or summary.statistics is None:
        raise RuntimeError(f"{path}: the recording has no summary (it was not finished)")
    ids = {channel.topic: cid for cid, channel in summary.channels.items()}
    counts = summary.statistics.channel_message_counts
    return {label: int(counts.get(ids.get(camera_topic(label), -1), 0)) for label in labels}


def display_counts(window, specs: list[str]) -> list[tuple[int, int, int]]:
    """(painted, captured, replaced before the dock drew it) of each camera now."""
    counts = []
    for spec in specs:
        status = window.camera_dock.cameras.camera(spec).status()
        counts.append((window.camera_dock.panel.tiles[spec].picture.painted_frames, status.captured, status.dropped))
    return counts


def camera_figures(window, specs: list[str], before: list, seconds: float, feed, path: str) -> dict:
    """The dock's figures over the run, then each camera's recording: taken, written, dropped."""
    after = display_counts(window, specs)
    statuses = feed.status()
    written = written_per_camera(path, list(statuses))
    recorded = {label: {"taken": s.taken, "sent": s.sent, "skipped": s.skipped, "written": written[label],
                        # the feed's own drops, and those sent that are not in the file
                        "dropped": s.dropped + max(s.sent - written[label], 0), "state": s.state}
                for label, s in statuses.items()}
    return {"count": len(specs), "size": list(SIZE), "fps": FPS,
            "painted_fps": [(a[0] - b[0]) / seconds for a, b in zip(after, before, strict=True)],
            "captured_fps": [(a[1] - b[1]) / seconds for a, b in zip(after, before, strict=True)],
            "display_dropped": [a[2] - b[2] for a, b in zip(after, before, strict=True)],
            "recorded": recorded, "dropped": sum(c["dropped"] for c in recorded.values())}


def format_cameras(c: dict) -> list[str]:
    def each(values) -> str:
        return ", ".join(f"{v:.1f}" for v in values)

    lines = [f"  cameras: {c['count']} × {c['size'][0]}×{c['size'][1]} {c['fps']:g} fps files: painted "
             f"{each(c['painted_fps'])} fps, captured {each(c['captured_fps'])} fps, not drawn (newer came) "
             f"{', '.join(str(d) for d in c['display_dropped'])}"]
    for label, r in c.get("recorded", {}).items():
        lines.append(f"  recorded {label}: taken {r['taken']}, written {r['written']}, dropped {r['dropped']} "
                     f"({r['skipped']} over the rate cap; feed {r['state']})")
    return lines
