"""Replay from the main window and the command line: a recording opens in a replay window
(read off the window's thread), a bad file is one message, and `telesim-gui replay` exits 2
with one line for a file it cannot play."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from telesim_gui import cli
from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.reader import Recording
from telesim_gui.ui.main_window import MainWindow


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    assert cli.main(["run", "--headless", "--source", "script:figure8", "--duration", "1.5",
                     "--record", str(path)]) == 0
    return path


def test_open_recording_shows_a_replay_window_and_a_bad_file_is_a_message(qtbot, recording, tmp_path):
    window = MainWindow(robot="ur3_t42", remember=False, offer_recovery=False)
    qtbot.addWidget(window)
    window.show()
    try:
        window.recordings.open(str(recording))
        qtbot.waitUntil(lambda: bool(window.recordings.replays.windows), timeout=30_000)
        replay = window.recordings.replays.windows[0]
        commands = [r.value for r in Recording(recording, {COMMAND})]
        assert replay.timeline.duration == pytest.approx(commands[-1].t - commands[0].t, abs=0.01)
        middle = commands[len(commands) // 2]
        sent = []
        replay.session.state_changed.connect(sent.append)  # what its renderer is handed
        replay.seek(middle.t)
        names = replay.loaded.profile.arm.joint_names
        assert np.allclose([sent[-1].joints[n] for n in names], middle.q)
        bad = tmp_path / "notes.mcap"
        bad.write_text("not a recording")
        failures = []
        window.recordings.replays.failed.connect(failures.append)
        window.recordings.open(str(bad))
        qtbot.waitUntil(lambda: bool(failures), timeout=10_000)
        assert "notes.mcap" in failures[0] and "Traceback" not in failures[0]
        assert len(window.recordings.replays.windows) == 1
        replay.close()
        qtbot.waitUntil(lambda: not window.recordings.replays.windows)
    finally:
        window.close()


def test_replay_command_refuses_what_is_not_a_recording(tmp_path):
    bad = tmp_path / "notes.mcap"
    bad.write_text("not a recording")
    result = subprocess.run([sys.executable, "-m", "telesim_gui", "replay", str(bad)], capture_output=True,
                            text=True, timeout=120, env={"QT_QPA_PLATFORM": "offscreen", **__import__("os").environ})
    assert result.returncode == 2
    assert "notes.mcap" in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_replay_command_opens_the_window_and_exits_0(recording):
    result = subprocess.run([sys.executable, "-m", "telesim_gui", "replay", str(recording), "--play",
                             "--quit-after", "3"], capture_output=True, text=True, timeout=120,
                            env={**__import__("os").environ, "QT_QPA_PLATFORM": "offscreen"})
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
