"""The replay window on a session recorded for the picture: the headless autopilot (what
`telesim-gui autopilot --record` runs) builds the first tower on the default profile, recording
samples, commands, cubes and the twin's study events to an MCAP file in the scene's own folder;
the replay window opens it and is seeked to the middle, mid-tower, its event ticks on the bar."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

from telesim_gui.core.task.autopilot_command import AutopilotOptions
from telesim_gui.core.task.autopilot_command import run as run_autopilot
from telesim_gui.ui.replay.app import ReplayUnavailable, open_replay
from telesim_gui.ui.screenshots.scene_kit import (
    SceneFailed,
    give_size,
    grab,
    let_run,
    twin_caught_up,
    wait_until,
)

SESSION_MINUTES = 0.5  # simulated: the autopilot builds its first three-cube tower in about that
PLOTS_S = 0.5  # the plots and the bar follow the seek on the window's next ticks


def record_session(work: Path) -> Path:
    """A short autopilot session recorded to work/session.mcap (its journal beside it)."""
    recording = work / "session.mcap"
    said = io.StringIO()
    with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
        code = run_autopilot(AutopilotOptions(out=work / "study", minutes=SESSION_MINUTES, record=recording,
                                              participant="REPLAY"))
    if code != 0 or not recording.is_file():
        lines = [line for line in said.getvalue().splitlines() if line.strip()]
        raise SceneFailed(f"the session to replay was not recorded: {lines[-1] if lines else f'exit {code}'}")
    return recording


def shoot(out_dir: Path, size: tuple[int, int], work: Path, renderer: str = "auto") -> list[Path]:
    recording = record_session(work)
    try:
        window = open_replay(recording, renderer=renderer)
    except ReplayUnavailable as exc:
        raise SceneFailed(str(exc)) from exc
    try:
        window.show()
        give_size(window, size)
        timeline = window.timeline
        window.seek(timeline.start + timeline.duration / 2)
        # The replay window draws at one size whatever its view's: its picture is not refitted.
        wait_until(twin_caught_up(window, fitted=False), "the replay's twin drawn at the middle")
        let_run(PLOTS_S)
        wait_until(twin_caught_up(window, fitted=False), "the replay's twin drawn after its plots")
        return [grab(window, out_dir / "replay-window.png", size)]
    finally:
        window.close()
