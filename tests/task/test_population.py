"""`telesim-gui autopilot --population N --jobs J`: simulated participants in worker processes,
written into one study folder by the parent, which alone holds the journal."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import pytest

from telesim_gui.cli import main
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.task.autopilot_command import AutopilotOptions, _open_study
from telesim_gui.core.task.population import plan, run_population
from telesim_gui.core.task.population_worker import run_participant

MINUTES = "0.15"  # 9 simulated seconds: seed 6 picks at ~6.7 s, seed 5 not yet (another person)
SHORT = 0.04  # where no event is needed: the participant only has to finish


def _events(folder, participant=None):
    with open(folder / "events.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return [(r["event"], r["t_s"], r["cube"]) for r in rows if participant in (None, r["participant_id"])]


def test_a_population_is_one_study_that_exports_and_analyzes(tmp_path, capsys):
    out = tmp_path / "study"
    code = main(["autopilot", "--out", str(out), "--minutes", MINUTES, "--population", "3", "--jobs", "2"])
    printed = capsys.readouterr()
    assert code == 0, printed.err
    assert "Traceback" not in printed.err
    for pid in ("P01", "P02", "P03"):  # a progress line as each finishes
        assert any(line.startswith("[") and f"] {pid} (seed " in line for line in printed.out.splitlines())
    assert "3 of 3 participant(s) finished, 0 failed, 0 stopped" in printed.out
    with StudyJournal.open(out) as journal:
        sessions = journal.sessions()
        assert sorted(s.participant_id for s in sessions) == ["P01", "P02", "P03"]
        assert all(s.state == "closed" for s in sessions)
        # Numbered in the order of their IDs, whichever worker finished first.
        assert [journal.participant(p).number for p in ("P01", "P02", "P03")] == [1, 2, 3]
        for s in sessions:
            assert (out / "sessions" / s.session_id / "ground_truth.csv").is_file()
    # The ideal hand: every participant the same run, each one a whole task phase.
    per = [_events(out, p) for p in ("P01", "P02", "P03")]
    assert per[0] == per[1] == per[2]
    kinds = [k for k, _, _ in per[0]]
    assert kinds[0] == "phase_start" and kinds[-1] == "phase_end" and "pick" in kinds
    assert main(["export", str(out), "--out", str(tmp_path / "again"), "--source", "auto"]) == 0
    assert _events(tmp_path / "again") == _events(out)
    assert main(["analyze", str(out), "--out", str(tmp_path / "tables"), "--source", "auto"]) == 0
    with open(tmp_path / "tables" / "participants.csv", newline="", encoding="utf-8") as f:
        assert len(list(csv.DictReader(f))) == 3


def test_a_participant_of_a_population_is_the_single_run_with_its_seed(tmp_path, capsys):
    """P02 of a population with base seed 5 runs with seed 6: `--participant P02 --seed 6` alone
    gives the same events at the same times (in another process, on its own)."""
    pop, alone = tmp_path / "pop", tmp_path / "alone"
    common = ["--minutes", MINUTES, "--operator", "novice"]
    main(["autopilot", "--out", str(pop), "--population", "2", "--jobs", "2", "--seed", "5", *common])
    main(["autopilot", "--out", str(alone), "--participant", "P02", "--seed", "6", *common])
    assert "Traceback" not in capsys.readouterr().err
    assert _events(pop, "P02") == _events(alone, "P02")
    assert _events(pop, "P02") != _events(pop, "P01")  # another seed, another person


def _raise_for_p02(loaded, job, setting, should_stop):
    """A participant whose run fails as a bug would (a stand-in for one: the others are real)."""
    if job.participant_id == "P02":
        raise RuntimeError("the twin fell over")
    return run_participant(loaded, job, setting, should_stop)


def _die_for_p02(loaded, job, setting, should_stop):
    """P02's worker process dies under it (as if killed)."""
    if job.participant_id == "P02":
        os._exit(3)
    return run_participant(loaded, job, setting, should_stop)


def _population(tmp_path, n, jobs, runner, should_stop=lambda: False, **more):
    """run_population as `autopilot` calls it, with a runner of the test's own."""
    options = AutopilotOptions(out=tmp_path / "study", minutes=SHORT, population=n, jobs=jobs, **more)
    loaded, journal, protocol = _open_study(options)
    with journal:
        return run_population(options, loaded, journal, protocol, should_stop, runner=runner), options.out


@pytest.mark.parametrize(("runner", "why"), [(_raise_for_p02, "failed: RuntimeError: the twin fell over"),
                                             (_die_for_p02, "ended unexpectedly (exit code 3)")])
def test_a_failing_participant_is_one_line_and_the_others_are_kept(tmp_path, capsys, runner, why):
    code, out = _population(tmp_path, 3, 2, runner)
    printed = capsys.readouterr()
    assert code == 1
    lines = [line for line in printed.err.splitlines() if "P02" in line]
    assert len(lines) == 1 and lines[0].startswith("P02 (seed 1):") and why in lines[0]
    assert "Traceback" not in printed.err
    with StudyJournal.open(out) as journal:
        assert sorted(s.participant_id for s in journal.sessions()) == ["P01", "P03"]
    assert "2 of 3 participant(s) finished, 1 failed" in printed.out


def _slow_p02(loaded, job, setting, should_stop):
    """P02 is given a long task, so that it is still running when the stop comes."""
    if job.participant_id == "P02":
        setting = replace(setting, minutes=10.0)
    return run_participant(loaded, job, setting, should_stop)


def test_a_stop_keeps_the_participants_finished_and_names_the_others(tmp_path, capsys):
    holder = {}

    def stop_after_the_first() -> bool:  # asked by the pool between participants
        return bool(holder) and len(holder["journal"].sessions()) >= 1

    options = AutopilotOptions(out=tmp_path / "study", minutes=SHORT, population=3, jobs=2)
    loaded, journal, protocol = _open_study(options)
    holder["journal"] = journal
    with journal:
        code = run_population(options, loaded, journal, protocol, stop_after_the_first, runner=_slow_p02)
    printed = capsys.readouterr()
    assert code == 0, printed.err
    with StudyJournal.open(options.out) as journal:
        assert [s.participant_id for s in journal.sessions()] == ["P01"]
    assert "stopped before they finished (not kept): P02" in printed.err
    assert "stopped before they started: P03" in printed.err
    assert (options.out / "events.csv").is_file()  # the study's files, with what was kept


def test_ctrl_c_to_the_terminal_stops_the_workers_without_a_traceback(tmp_path):
    """SIGINT to the whole process group, as a terminal's Ctrl+C: the parent stops the workers
    (which ignore it themselves), keeps what finished, and exits 0 saying so."""
    out = tmp_path / "study"
    proc = subprocess.Popen([sys.executable, "-m", "telesim_gui", "autopilot", "--out", str(out), "--minutes", "0.05",
                             "--speed", "1", "--population", "4", "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        first = ""
        while not first.startswith("["):  # (a note comes first) until the first participant is in
            first = proc.stdout.readline()
            assert first, proc.stderr.read()
        assert first.startswith("[1/4] "), first
        os.killpg(proc.pid, signal.SIGINT)
        rest, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    assert "autopilot: stopped by SIGINT" in err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    with StudyJournal.open(out) as journal:
        kept = [s.participant_id for s in journal.sessions()]
    assert 1 <= len(kept) < 4
    assert f"{len(kept)} of 4 participant(s) finished" in rest
    deadline = time.monotonic() + 30  # no worker left behind
    while _children_of(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _children_of(proc.pid)


def _children_of(pid: int) -> list[int]:
    found = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in found]


def test_population_options_are_checked(tmp_path, capsys):
    out = str(tmp_path / "x")
    assert main(["autopilot", "--out", out, "--population", "0"]) == 2
    assert main(["autopilot", "--out", out, "--population", "2", "--participant", "P7"]) == 2
    assert main(["autopilot", "--out", out, "--population", "2", "--record", str(tmp_path / "r.mcap")]) == 2
    assert main(["autopilot", "--out", out, "--jobs", "2"]) == 2  # without --population
    assert main(["autopilot", "--out", out, "--population", "2", "--jobs", "0"]) == 2
    assert main(["autopilot", "--out", out, "--seed", "-1"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("autopilot: ") >= 6
    assert not (tmp_path / "x").exists()  # refused before anything was written


def test_the_plan_names_and_seeds_participants():
    assert [(j.participant_id, j.seed) for j in plan(3, 10)] == [("P01", 10), ("P02", 11), ("P03", 12)]
    assert plan(120, 0)[-1].participant_id == "P120" and plan(120, 0)[0].participant_id == "P001"
