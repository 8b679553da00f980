"""The Cameras dock's cameras, recorded with the window's recordings (the Record button and every
study phase), and a study's own cameras (its protocol's `cameras:`) opened in the dock.

The cameras live in the window's process (the dock shows them), but their pictures must reach
the recording without passing through the pipeline's process, whose interpreter the 500 Hz loop
needs to itself, and without the window's thread encoding them. So while a recording runs, a
CameraFeed (core/recording/camera_feed.py) takes every picture each camera captures (it is the
camera's frame listener), encodes it as JPEG on threads of its own (OpenCV lets go of the
interpreter while it encodes) and sends it straight to the recording's writer process, at the
address the recording's status carries.

The feed starts once the pipeline has answered (the address is in its next status, polled here
every POLL_MS) and stops when the recording does. A Stop loses no picture already taken: the
writer tells the feed the recording ends and reads what it still sends before it ends the file
(camera_sink.py), and stopping the feed here waits for its last pictures on a thread of its own,
never on the window's. A camera added while recording is recorded from the
next recording on (a recording's channels are fixed when its feed starts).
"""

from __future__ import annotations

import threading

from PySide6.QtCore import QObject, QTimer

from telesim_gui.core.recording.camera_feed import CameraFeed

POLL_MS = 250
DEFAULT_FPS, DEFAULT_QUALITY = 30.0, 80  # the Record button's; a study's come from its protocol


def recording_labels(specs: list[str], names: dict[str, str]) -> dict[str, str]:
    """Each camera's label in a recording (its channel /camera/<label>/compressed): the name a
    protocol gave it, else cam0, cam1, … in the dock's order (skipping names already taken)."""
    labels: dict[str, str] = {}
    taken = {names[spec] for spec in specs if spec in names}
    n = 0
    for spec in specs:
        if spec in names:
            labels[spec] = names[spec]
            continue
        while f"cam{n}" in taken:
            n += 1
        labels[spec] = f"cam{n}"
        taken.add(labels[spec])
    return labels


class RecordingCameras(QObject):
    def __init__(self, window, control, dock, study_mode) -> None:
        """`control`: the window's RecordingControl; `dock`: its CameraDock; `study_mode`: the
        StudyMode whose sessions bring their protocol's cameras."""
        super().__init__(window)
        self.window, self.control, self.dock, self.study = window, control, dock, study_mode
        self.names: dict[str, str] = {}  # spec -> the name a study's protocol gave it
        self.feed: CameraFeed | None = None
        self.problem = ""  # why the last recording has no pictures, for the status bar
        self._fed_path = ""  # the recording the feed (or its refusal) belongs to
        self._timer = QTimer(self)
        self._timer.setInterval(POLL_MS)
        self._timer.timeout.connect(self.follow)
        self._timer.start()
        control.changed.connect(self.follow)
        study_mode.session_changed.connect(self._study_cameras)

    # --- the study's cameras ------------------------------------------------------------------
    def _study_cameras(self, session) -> None:
        protocol = getattr(session, "protocol", None)
        cameras = list(getattr(protocol, "cameras", None) or [])
        if not cameras:
            return
        self.names.update({c.spec: c.name for c in cameras})
        missing = [c.spec for c in cameras if c.spec not in self.dock.cameras.specs]
        if missing:
            problems = self.dock.panel.open(missing)
            self.dock.show()
            if problems:
                self.window.statusBar().showMessage(f"Study camera: {problems[0]}", 10_000)

    # --- recording ------------------------------------------------------------------------------
    def follow(self) -> None:
        """Start the feed when a recording is running and its address known; stop it when the
        recording ends. Called on every change of the recording and every POLL_MS."""
        path = self.control.path if not self.control.pending else ""
        if self.feed is not None and path != self._fed_path:
            self._stop_feed()
        if path and path != self._fed_path:
            self._start_feed(path)

    def _start_feed(self, path: str) -> None:
        c = self.window.controller
        specs = self.dock.cameras.specs
        if c is None or not specs:
            self._fed_path = path  # nothing to feed into this one
            return
        sink = c.recording_status().camera_sink
        if sink is None:
            return  # not in the pipeline's status yet (or a recorder that takes no pictures): asked again
        labels = recording_labels(specs, self.names)
        cameras = {labels[spec]: self.dock.cameras.camera(spec) for spec in specs}
        fps, quality = self._settings()
        self._fed_path = path
        # A camera that is not open now (never opened, or lost) is still fed: its pictures are
        # recorded from when it comes back. Said once, so a recording never silently lacks one.
        absent = [label for spec, label in labels.items()
                  if (report := self.dock.cameras.report(spec)) is None or report.state != "connected"]
        try:
            self.feed = CameraFeed({k: v for k, v in cameras.items() if v is not None}, sink, fps, quality)
            self.problem = f"no picture yet from camera {', '.join(absent)} (see the Cameras dock)" if absent else ""
        except ValueError as exc:
            self.problem = f"the cameras are not recorded: {exc}"
        if self.problem:
            self.window.statusBar().showMessage(f"Recording: {self.problem}", 10_000)

    def _settings(self) -> tuple[float, int]:
        session = getattr(self.study, "session", None)
        plan = getattr(getattr(session, "protocol", None), "camera_recording", None)
        if self.control.by_study and plan is not None:
            return float(plan.fps), int(plan.quality)
        return DEFAULT_FPS, DEFAULT_QUALITY

    def _stop_feed(self) -> None:
        feed, self.feed, self._fed_path = self.feed, None, ""
        if feed is not None:  # its last pictures are sent on a thread of its own, up to ~2 s
            threading.Thread(target=feed.stop, name="camera-feed-stop", daemon=True).start()

    def lines(self) -> list[str]:
        """One line per camera being recorded (for the REC label's tooltip)."""
        feed = self.feed
        return [] if feed is None else [status.line for status in feed.status().values()]

    def close(self) -> None:
        self._timer.stop()
        feed, self.feed = self.feed, None
        if feed is not None:
            feed.stop(timeout=1.0)
