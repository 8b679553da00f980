"""The autopilot builds towers through the real pipeline, and the twin sees what it did."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.headless import AutopilotRun, compare, run_headless

# A tower takes the autopilot 18–35 simulated seconds on these profiles; 45 s is one or two.
SIMULATED_S = 45.0


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def run(request) -> tuple[str, AutopilotRun]:
    return request.param, run_headless(load_profile(request.param, deep=False), SIMULATED_S)


def test_builds_a_tower_and_the_twin_detects_exactly_what_it_did(run):
    robot, result = run
    assert result.towers >= 1, f"{robot}: no tower in {SIMULATED_S:.0f} s"
    assert compare(result) == [], f"{robot}: {compare(result)}"
    kinds = [e.kind for e in result.detected]
    assert "drop" not in kinds and "collapse" not in kinds
    assert kinds.count("tower") == result.towers
    # Each tower is three picks and three places, one cube of each name.
    first = kinds.index("tower")
    picked = [e.cube for e in result.detected[:first] if e.kind == "pick"]
    assert sorted(picked) == sorted(c.name for c in load_profile(robot, deep=False).profile.task.cubes)


def test_runs_on_the_simulated_clock(run):
    robot, result = run
    # How fast is the benchmark's business (`telesim-gui autopilot` prints it), not a test's.
    assert result.simulated_s == pytest.approx(SIMULATED_S, abs=0.01)
    assert max(e.t for e in result.detected) <= SIMULATED_S


def test_detections_follow_the_intents_in_time(run):
    _, result = run
    picks_meant = [i.t for i in result.intended if i.kind == "pick"]
    picks_seen = [e.t for e in result.detected if e.kind == "pick"]
    # The autopilot marks a pick when the grip has closed; the twin sees it once the cube rises.
    for meant, seen in zip(picks_meant, picks_seen, strict=False):
        assert 0.0 <= seen - meant < 2.0


def test_compare_names_the_first_disagreement():
    from telesim_gui.core.task.autopilot import Intent
    from telesim_gui.core.task.detector import TaskEvent

    meant = [Intent("pick", 1.0, "left"), Intent("place", 2.0, "left"), Intent("pick", 3.0, "right")]
    problems = compare(AutopilotRun(intended=meant, detected=[
        TaskEvent("pick", 1.1, "left"), TaskEvent("place", 2.2, "left"), TaskEvent("pick", 3.1, "front")]))
    assert problems == ["event 3: the autopilot did pick right, the twin saw pick front"]
    # A drop is never scripted: it is reported wherever it falls.
    problems = compare(AutopilotRun(intended=meant[:2], detected=[TaskEvent("pick", 1.1, "left"),
                                                                  TaskEvent("drop", 2.5, "left")]))
    assert problems == ["the twin saw a drop at 2.5 s of left"]
    assert compare(AutopilotRun(intended=[Intent("pick", 1.0, "a")], detected=[TaskEvent("pick", 1.2, "a")])) == []
    assert np.isnan(AutopilotRun().speedup)
