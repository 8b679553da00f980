"""`telesim-gui recording repair FILE` through the real command line, in a process of its own."""

from __future__ import annotations

import subprocess
import sys

import pytest
from mcap.reader import make_reader

from telesim_gui import cli
from telesim_gui.core.recording.durable import END
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.repair import has_summary
from telesim_gui.core.recording.taps import PipelineTap

from .conftest import JOINTS, synthetic_cycle

pytestmark = pytest.mark.skipif(
    "recording" not in cli.COMMANDS,
    reason="telesim_gui/cli.py does not route `recording` yet (COMMANDS entry and _add_recording)")


def _killed_recording(path):
    """A recording as a kill between two checkpoints leaves it: whole chunks, no summary."""
    with SessionRecorder(path) as recorder:
        tap = PipelineTap(recorder, JOINTS)
        for k in range(1000):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
    with path.open("rb") as fh:
        first = min(c.chunk_start_offset + c.chunk_length for c in make_reader(fh).get_summary().chunk_indexes)
    path.write_bytes(path.read_bytes()[:first] + END)
    assert not has_summary(path)


def test_recording_repair_in_a_process_of_its_own(tmp_path):
    path = tmp_path / "killed.mcap"
    _killed_recording(path)
    done = subprocess.run([sys.executable, "-m", "telesim_gui", "recording", "repair", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"{path}: repaired: ") and done.stdout.count("\n") == 1
    assert has_summary(path)
    again = subprocess.run([sys.executable, "-m", "telesim_gui", "recording", "repair", str(path)],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and "nothing to repair" in again.stdout


def test_a_missing_file_is_one_line_and_exit_2(tmp_path, capsys):
    missing = tmp_path / "missing.mcap"
    assert cli.main(["recording", "repair", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err == f"{missing}: cannot be read (No such file or directory)\n"
