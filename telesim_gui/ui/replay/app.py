"""Opening a recording for replay: from the command line (`run_replay`) or the main window
(`open_replay`). Whatever makes a file unplayable — not a recording, no commands, a robot
profile that is missing or has other joints — is one line naming the file, never a traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication

from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import DEFAULT_PROFILE, LoadedProfile
from telesim_gui.core.recording.timeline import ReplayTimeline
from telesim_gui.core.twin.profile_checks import load_checked_profile
from telesim_gui.ui.event_loop import application, run_until_closed
from telesim_gui.ui.replay.window import ReplayWindow

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2
SCREENSHOT_TIMEOUT_S = 60


class ReplayUnavailable(ValueError):
    """The file cannot be replayed; the message is one line for people."""


def load_replay(path: Path | str, robot: str | None = None) -> tuple[ReplayTimeline, LoadedProfile]:
    """The recording and the profile to show it on: `robot`, else the one the recording names."""
    try:
        timeline = ReplayTimeline.load(path)
    except ValueError as exc:  # RecordingUnreadable is one too
        raise ReplayUnavailable(str(exc)) from exc
    except OSError as exc:
        raise ReplayUnavailable(f"{path}: cannot be read ({exc.strerror})") from exc
    ref = robot or timeline.robot
    if ref is None:
        ref = DEFAULT_PROFILE
        timeline.warning = timeline.warning or f"{path}: the recording names no robot; shown on {ref}"
    try:
        loaded = load_checked_profile(ref)
    except ProfileInvalid as exc:
        first = exc.problems[0] if exc.problems else "invalid"
        raise ReplayUnavailable(f"{path}: recorded on robot '{ref}', which cannot be loaded ({first})") from exc
    names = tuple(loaded.profile.arm.joint_names)
    if names != timeline.joint_names:
        raise ReplayUnavailable(f"{path}: recorded for joints {', '.join(timeline.joint_names)}; "
                                f"{loaded.label} has {', '.join(names)}")
    return timeline, loaded


def open_replay(path: Path | str, robot: str | None = None, renderer: str | None = "auto") -> ReplayWindow:
    """A replay window for the file (not shown yet); raises ReplayUnavailable."""
    timeline, loaded = load_replay(path, robot)
    return ReplayWindow(timeline, loaded, renderer=renderer)


def _screenshot_when_drawn(app: QApplication, window: ReplayWindow, path: Path, result: dict) -> None:
    waited = {"ms": 0}

    def attempt():
        waited["ms"] += 200
        drawn = window.twin_view.has_frame and window.renderer is not None and window.renderer.renderer is not None
        if not drawn and waited["ms"] < SCREENSHOT_TIMEOUT_S * 1000:
            QTimer.singleShot(200, attempt)
            return
        if not drawn:
            print(f"{path}: no twin frame was drawn within {SCREENSHOT_TIMEOUT_S} s", file=sys.stderr)
            result["code"] = EXIT_FAILURE
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            if not window.grab().save(str(path)):
                print(f"{path}: the screenshot could not be written", file=sys.stderr)
                result["code"] = EXIT_FAILURE
            else:
                print(f"wrote {path}")
        window.close()
        app.quit()

    QTimer.singleShot(500, attempt)


def run_replay(path: Path | str, quit_after: float | None = None, screenshot: Path | None = None, *,
               robot: str | None = None, renderer: str = "auto", play: bool = False) -> int:
    """`telesim-gui replay FILE`: 0 when closed, 2 (and one line on stderr) for a file that
    cannot be replayed. `play`: start playing at once (paused at the start otherwise)."""
    try:
        timeline, loaded = load_replay(path, robot)
    except ReplayUnavailable as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    if timeline.warning:
        print(timeline.warning, file=sys.stderr)
    app = application()
    window = ReplayWindow(timeline, loaded, renderer=renderer)
    window.show()
    if play:
        window.play()
    result = {"code": EXIT_OK}
    if screenshot is not None:
        _screenshot_when_drawn(app, window, Path(screenshot), result)
    run_until_closed(app, window, quit_after)
    return result["code"]
