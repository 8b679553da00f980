"""`run --headless` with no --duration runs until Ctrl+C or SIGTERM, and either ends it cleanly:
outputs stopped, the commands CSV and the MCAP recording written out whole, exit 0 with the
summary. Real subprocesses and real signals; every wait is bounded and none is timed."""

from __future__ import annotations

import csv
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from mcap.reader import make_reader

from telesim_gui.core.config.registry import load_profile
from telesim_gui.testing.rosbridge_server import RosbridgeServer

SUMMARY = re.compile(r"ur3_t42: (\d+) commands at [\d.]+ Hz from script:figure8; .*wrote (\d+) rows to ")
RECORDED = re.compile(r"recorded (\d+) of (\d+) messages to ")
OFFSET = 0.002  # rad: the stand-in robot reports the last command it got, this far off
UR3_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return bool(condition())


def start_run(*extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "telesim_gui", "run", "--headless", "--source", "script:figure8",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop_with(proc: subprocess.Popen, sig: signal.Signals, running) -> tuple[str, str]:
    """Wait until `running()` says the run is under way, send `sig`, and collect its output."""
    try:
        started = wait_for(lambda: running() or proc.poll() is not None, timeout=120)
        assert started, "the run never got under way"
        assert proc.poll() is None, f"the run ended by itself: {proc.communicate(timeout=60)}"
        proc.send_signal(sig)
        return proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:  # only if the test itself failed above: leave nothing running
            proc.kill()
            proc.communicate(timeout=30)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_ends_an_endless_run_with_its_files_whole(tmp_path, sig):
    record, commands = tmp_path / "x.mcap", tmp_path / "c.csv"
    proc = start_run("--record", str(record), "--commands-csv", str(commands))
    # 40 kB of rows: the writer has flushed a few buffers, so the loop has run for a while.
    out, err = stop_with(proc, sig, lambda: commands.exists() and commands.stat().st_size > 40_000)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and f"run: stopped by {sig.name}" in err
    summary = SUMMARY.search(out)
    assert summary, out
    released, rows = int(summary.group(1)), int(summary.group(2))

    text = commands.read_text(encoding="utf-8")
    assert text.endswith("\n")  # the last row is whole
    table = list(csv.reader(text.splitlines()))
    header, body = table[0], table[1:]
    assert header[:2] == ["t_s", "engaged"] and header[-2:] == ["gripper", "hold_reason"]
    assert all(len(row) == len(header) for row in body)
    assert len(body) == rows == released > 400  # every released command, none lost at the end

    recorded = RECORDED.search(out)
    assert recorded, out
    with record.open("rb") as f:
        reader = make_reader(f)
        messages = sum(1 for _ in reader.iter_messages())  # readable to the end: summary written
        summary_section = reader.get_summary()
    assert summary_section is not None and summary_section.statistics.message_count == messages
    assert messages == int(recorded.group(1)) > 0


def test_sigterm_stops_the_robot_output_before_closing_it(tmp_path):
    """A ROS output on the rosbridge stand-in, with a stand-in robot that reports every command
    it is sent, OFFSET away: after SIGTERM the last message the output publishes is the E-stop's
    hold — where the robot says it is — so the output was stopped, not merely closed."""
    home = load_profile("ur3_t42", deep=False).profile.arm.home
    topic = "/forward_position_controller/commands"
    with RosbridgeServer() as server:
        reporting = threading.Event()
        reports: list[np.ndarray] = []  # every position the robot said it was at

        def robot() -> None:
            while not reporting.is_set():
                sent = server.messages(topic)
                at = sent[-1]["data"] if sent else home
                position = [v + OFFSET for v in at]
                reports.append(np.array(position))
                server.publish("/joint_states", {"header": {"stamp": {"secs": 1, "nsecs": 0}},
                                                 "name": UR3_JOINTS, "position": position,
                                                 "velocity": [], "effort": []})
                time.sleep(0.01)

        reporter = threading.Thread(target=robot, daemon=True)
        reporter.start()
        try:
            proc = start_run("--output", f"ros://127.0.0.1:{server.port}", "--commands-csv",
                             str(tmp_path / "c.csv"))
            out, err = stop_with(proc, signal.SIGTERM, lambda: len(server.messages(topic)) > 50)
        finally:
            reporting.set()
            reporter.join(2.0)
        assert proc.returncode == 0, err
        assert SUMMARY.search(out), out
        *commands, last = [np.array(m["data"]) for m in server.messages(topic)]
    # The hold is a position the robot reported (some command + OFFSET, or home + OFFSET before
    # the first), which no command of the pipeline is.
    assert any(np.allclose(last, r, rtol=0, atol=1e-9) for r in reports), last
    assert not any(np.allclose(last, q, rtol=0, atol=1e-9) for q in commands)
