"""SIGTERM and Ctrl+C end a simulated session where it is: the journal, the exports and the
recording are written out whole, and the command says it was stopped."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from mcap.reader import make_reader


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_stopping_signal_ends_the_autopilot_with_its_files_whole(tmp_path, sig):
    out, record = tmp_path / "study", tmp_path / "session.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "telesim_gui", "autopilot", "--out", str(out), "--minutes", "10",
                             "--speed", "2", "--record", str(record)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        # The session is under way once the journal holds it and the recording has grown.
        while time.monotonic() < deadline and not (record.exists() and record.stat().st_size > 50_000):
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert f"autopilot: stopped by {sig.name}" in stderr, stderr
    assert "Traceback" not in stderr
    assert (out / "sessions.csv").is_file() and (out / "events.csv").is_file(), stdout
    with record.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 0  # closed with its summary
        assert sum(1 for _ in reader.iter_messages()) == summary.statistics.message_count
