"""After an assist the twin finished, the simulated operator goes on from where the twin left
the hand: its own move to the lift (after a grasp) or the retreat (after a place) is left out,
and only that one; after an assist it did itself (the fallback), every move of its own stays."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.task.autopilot import TowerAutopilot, _Step
from telesim_gui.core.task.autopilot_assist import skip_own_move

POSE = (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))


def _way():
    names = ("above cube", "grasp", "lift", "over tower", "release", "retreat")
    return {name: (np.array([0.1 * k, 0.0, 0.3]), POSE[1]) for k, name in enumerate(names)}


def _assisted():
    return TowerAutopilot._assisted_steps(_way(), "front", np.zeros(3), 1, np.zeros(3), (0.01, 0.05))


def _moves(steps):
    return [next(name for name, pose in _way().items() if np.array_equal(pose[0], s.pose[0]))
            for s in steps if s.kind == "move"]


def test_the_lift_and_the_retreat_are_the_operators_own_moves():
    steps = _assisted()
    assert [s.kind for s in steps].count("assist") == 2
    own = [name for s, name in zip([s for s in steps if s.kind == "move"], _moves(steps), strict=True) if s.own]
    assert own == ["lift", "retreat"]


def test_a_finished_grasp_leaves_out_the_lift_and_a_finished_place_the_retreat():
    steps = _assisted()[2:]  # the grasp's assist step done: from its pick mark on
    skip_own_move(steps)
    assert _moves(steps) == ["over tower", "retreat"]
    steps = steps[[s.kind for s in steps].index("assist") + 1:]  # the place's assist done
    skip_own_move(steps)
    assert _moves(steps) == []


def test_no_own_move_of_a_later_assist_is_left_out():
    steps = [_Step("mark", mark="pick"), _Step("move", POSE), _Step("assist"), _Step("move", POSE, own=True)]
    skip_own_move(steps)
    assert len(steps) == 4 and steps[-1].own
