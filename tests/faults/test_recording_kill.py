"""Recordings that survive a kill: real `telesim-gui` processes and the window's pipeline process,
stopped with real signals. SIGTERM and SIGINT close the recording with its summary, nothing lost
against the commands CSV; after SIGKILL the file is still one the mcap library reads — make_reader
and the non-seeking reader — short of at most the last second: the recording's own writer process
finishes it with its summary, and when that is killed too `recording repair` gives it back. Every wait is bounded by a condition; no speed is asserted. (autopilot's SIGTERM and SIGINT:
test_autopilot_signals.py.)"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import pytest
from mcap.reader import NonSeekingReader, make_reader

from telesim_gui.commands.recording import repair
from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.repair import has_summary

LOST_AT_MOST_S = 1.0


def wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return bool(condition())


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "telesim_gui", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def signal_once(proc: subprocess.Popen, sig: signal.Signals, under_way) -> tuple[str, str]:
    """Wait until `under_way()`, send `sig` to that one process, and collect its output."""
    try:
        assert wait_for(lambda: under_way() or proc.poll() is not None, timeout=120), "never got under way"
        assert proc.poll() is None, f"it ended by itself: {proc.communicate(timeout=60)}"
        proc.send_signal(sig)
        return proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:  # only if the test failed above: leave nothing running
            proc.kill()
            proc.communicate(timeout=30)


def read_with_mcap(path) -> int:
    """The messages, read by make_reader (seeking: its summary, or the linear scan it falls back
    to) and by the non-seeking reader, which must agree."""
    with path.open("rb") as fh:
        seeking = sum(1 for _ in make_reader(fh).iter_messages())
    with path.open("rb") as fh:
        linear = sum(1 for _ in NonSeekingReader(fh).iter_messages())
    assert seeking == linear
    return seeking


def last_csv_time(path) -> float:
    rows = list(csv.reader(path.read_text(encoding="utf-8").splitlines()))
    whole = [row for row in rows[1:] if len(row) == len(rows[0])]  # a kill may cut the last row
    return float(whole[-1][0])


def recorded_command_times(path) -> list[float]:
    return [r.value.t for r in Recording(path, {COMMAND})]


def commands_on_disk(path) -> int:
    """How many commands the file holds so far (it is read while its recorder writes it)."""
    return len(recorded_command_times(path)) if path.exists() and path.stat().st_size > 8 else 0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_stopping_signal_closes_runs_recording_with_its_summary_and_loses_nothing(tmp_path, sig):
    record, commands = tmp_path / "x.mcap", tmp_path / "c.csv"
    proc = start("run", "--headless", "--source", "script:figure8", "--record", str(record),
                 "--commands-csv", str(commands))
    out, err = signal_once(proc, sig, lambda: commands.exists() and commands.stat().st_size > 40_000)
    assert proc.returncode == 0 and f"stopped by {sig.name}" in err, err
    assert has_summary(record)
    with record.open("rb") as fh:
        assert make_reader(fh).get_summary().statistics.message_count == read_with_mcap(record)
    times = recorded_command_times(record)
    assert len(times) > 400 and times[-1] == pytest.approx(last_csv_time(commands), abs=1e-6)


def test_after_sigkill_of_run_its_writer_finishes_the_recording_short_of_at_most_a_second(tmp_path):
    # The recording is written by a process of its own (core/recording/recorder_process.py): when
    # `run` is killed, the writer reads end of file, writes what came and the summary, and exits.
    record, commands = tmp_path / "x.mcap", tmp_path / "c.csv"
    proc = start("run", "--headless", "--source", "script:figure8", "--record", str(record),
                 "--commands-csv", str(commands))
    signal_once(proc, signal.SIGKILL, lambda: commands.exists() and commands.stat().st_size > 60_000)
    assert proc.returncode == -signal.SIGKILL
    assert wait_for(lambda: has_summary(record), timeout=60)
    messages = read_with_mcap(record)
    times = recorded_command_times(record)
    assert messages > len(times) > 400
    assert last_csv_time(commands) - times[-1] <= LOST_AT_MOST_S
    with record.open("rb") as fh:
        assert make_reader(fh).get_summary().statistics.message_count == messages


def test_after_sigkill_of_run_and_its_writer_the_recording_reads_and_repairs(tmp_path, capsys):
    # As a power cut would: the whole process group at once, so nobody writes the summary.
    record, commands = tmp_path / "x.mcap", tmp_path / "c.csv"
    proc = subprocess.Popen([sys.executable, "-m", "telesim_gui", "run", "--headless", "--source",
                             "script:figure8", "--record", str(record), "--commands-csv", str(commands)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert wait_for(lambda: commands.exists() and commands.stat().st_size > 60_000, timeout=120)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    time.sleep(0.5)  # the group's last process gone: the file no longer changes
    messages = read_with_mcap(record)  # before: RecordLengthLimitExceeded from make_reader
    times = recorded_command_times(record)
    assert messages > len(times) > 400
    assert last_csv_time(commands) - times[-1] <= LOST_AT_MOST_S
    # No summary (nobody wrote one); repair gives it back, with every message kept.
    assert not has_summary(record)
    assert repair(record) == 0 and "repaired" in capsys.readouterr().out
    assert has_summary(record) and read_with_mcap(record) == messages


def test_after_sigkill_autopilots_recording_reads_with_mcap(tmp_path):
    record = tmp_path / "a.mcap"
    proc = start("autopilot", "--out", str(tmp_path / "study"), "--minutes", "30", "--speed", "1",
                 "--record", str(record))
    # 2 s of the simulation's 50 Hz commands on disk: the run is well under way.
    signal_once(proc, signal.SIGKILL, lambda: commands_on_disk(record) > 100)
    times = recorded_command_times(record)
    assert read_with_mcap(record) > len(times) > 100
    assert times == sorted(times)


# --- the window's pipeline process (core/teleop/host.py) ------------------------------------------
@pytest.fixture
def pipeline_process():
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.teleop.client import TeleopClient

    client = TeleopClient(load_profile("ur3_t42", deep=False))
    client.start()
    try:
        assert client.wait_ready(120), client.error
        yield client
    finally:
        client.stop()


def _record_in(client, path, written: int) -> None:
    from telesim_gui.core.teleop.requests import StartRecording

    assert client.submit(StartRecording(str(path))).wait(30) == str(path)

    def enough() -> bool:
        client.poll(wait=0.01)
        return client.recording_status().written > written

    assert wait_for(enough, timeout=60)


def _dead(client) -> bool:
    client.poll(wait=0.01)
    return client.health == "dead"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_stopping_signal_to_the_pipeline_process_closes_its_recording(pipeline_process, tmp_path, sig):
    path = tmp_path / "window.mcap"
    _record_in(pipeline_process, path, written=2000)
    os.kill(pipeline_process.pid, sig)
    assert wait_for(lambda: _dead(pipeline_process), timeout=60)
    assert has_summary(path)
    with path.open("rb") as fh:
        assert make_reader(fh).get_summary().statistics.message_count == read_with_mcap(path) > 2000


def test_after_sigkill_the_pipeline_process_recording_is_finished_by_its_writer(pipeline_process, tmp_path):
    path = tmp_path / "window.mcap"
    _record_in(pipeline_process, path, written=2000)
    pipeline_process.poll()
    os.kill(pipeline_process.pid, signal.SIGKILL)
    assert wait_for(lambda: _dead(pipeline_process), timeout=60)
    last_seen = pipeline_process.latest.get().t  # the last command the window saw, pipeline time
    # Its recording's writer is a process of its own: it sees end of file and finishes the file.
    assert wait_for(lambda: has_summary(path), timeout=60)
    assert read_with_mcap(path) > 1000  # before: RecordLengthLimitExceeded from make_reader
    times = recorded_command_times(path)
    assert times and last_seen - times[-1] <= LOST_AT_MOST_S
