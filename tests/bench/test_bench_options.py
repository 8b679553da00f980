"""`bench --record --load N`, `bench-recorder` and `synthetic-study`: what the benchmark and the
study tools print, from the real command line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from telesim_gui.core.bench.load import busy_load, cores


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "telesim_gui", *args], capture_output=True, text=True,
                          timeout=timeout)


def _spinners() -> int:
    """This process's busy children (others on a shared machine may run their own benches)."""
    count = 0
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent = int((entry / "stat").read_text().rpartition(")")[2].split()[1])
                if parent == os.getpid() and (entry / "cmdline").read_bytes().endswith(
                        b"-c\x00while True:\n    pass\n\x00"):
                    count += 1
            except (OSError, ValueError, IndexError):
                continue
    return count


def test_bench_records_each_pipeline_run_with_busy_processes_beside_it():
    result = cli("bench", "--duration", "1", "--scripts", "figure8", "--record", "--load", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["record"] is True and report["load_per_core"] == 1 and report["load_processes"] == cores()
    recorded = report["trajectories"]["figure8"]["recording"]
    assert recorded["written"] > 500 and recorded["error"] is None  # a second of commands and samples
    assert recorded["received"] == recorded["written"] + recorded["dropped"]
    assert "recording" not in report["baseline"]["trajectories"]["figure8"]  # the baseline records nothing
    assert isinstance(report["load_average"], float)
    assert _spinners() == 0  # the busy processes ended with the benchmark


def test_busy_load_starts_and_ends_its_processes():
    before = _spinners()
    with busy_load(2) as started:
        assert started == 2 * cores() and _spinners() == before + started
    assert _spinners() == before


def test_bench_refuses_a_negative_load():
    result = cli("bench", "--load", "-1")
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "--load" in result.stderr


def test_bench_recorder_prints_its_figures(tmp_path):
    out = tmp_path / "r.mcap"
    result = cli("bench-recorder", "--seconds", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["received"] == report["written"] > 0 and report["dropped"] == 0
    assert out.stat().st_size > 0 and report["file_mb"] > 0


def test_synthetic_study_writes_what_analyze_reads(tmp_path):
    result = cli("synthetic-study", str(tmp_path / "study"), "--participants", "6", "--seed", "3")
    assert result.returncode == 0, result.stderr
    assert {p.name for p in (tmp_path / "study").iterdir()} == {"events.csv", "sessions.csv", "questionnaire.csv"}
    analysed = cli("analyze", str(tmp_path / "study"), "--out", str(tmp_path / "figures"))
    assert analysed.returncode == 0, analysed.stderr
    assert any((tmp_path / "figures").iterdir())
    assert os.path.isdir(tmp_path / "figures")
