"""The simulated novice's calibration effects (core/task/operator_model.py): a seed draws a person
(person_spread), and depth is judged afresh at each new place (bias_spread_per_m)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from telesim_gui.core.task.operator_model import (
    EXPERT,
    NOVICE,
    HumanOperator,
    OperatorModel,
    individual,
)
from tests.task.test_operator_model import HOME, PATH, QUIET, Waypoints, _play


def test_a_seed_draws_a_person_whose_hand_trembles_as_theirs_does():
    people = [HumanOperator(replace(NOVICE, seed=s), Waypoints(PATH)).person for s in range(40)]
    tremors = np.array([p.tremor_m for p in people])
    biases = np.array([p.bias_per_m for p in people])
    # Lognormal around the preset: spread on the log scale as person_spread, the median near it.
    assert np.std(np.log(tremors / NOVICE.tremor_m)) == pytest.approx(NOVICE.person_spread, rel=0.35)
    assert 0.75 * NOVICE.tremor_m < np.median(tremors) < 1.33 * NOVICE.tremor_m
    assert np.all(np.sign(biases) == np.sign(NOVICE.bias_per_m))  # still short, by more or less
    assert len(set(tremors)) == 40 and len(set(biases)) == 40
    # The same seed is the same person; a steadier person's still hand trembles less, as drawn.
    assert HumanOperator(replace(NOVICE, seed=3), Waypoints(PATH)).person == people[3]
    steady, shaky = int(np.argmin(tremors)), int(np.argmax(tremors))
    rms = []
    for s in (steady, shaky):
        model = replace(NOVICE, seed=s, bias_per_m=0.0, bias_spread_per_m=0.0, pause_rate_hz=0.0)
        human = HumanOperator(model, Waypoints([HOME], seconds=20.0))
        out = _play(human, 20.0)
        rms.append(float(np.mean((out["pos"][out["t"] > 2.0] - HOME).std(axis=0))))
        assert rms[-1] == pytest.approx(human.person.tremor_m, rel=0.4)
    assert rms[1] > 1.5 * rms[0]


def test_without_a_spread_the_person_is_the_model():
    model = replace(NOVICE, person_spread=0.0)
    assert individual(model, np.random.default_rng(5)) is model
    assert HumanOperator(EXPERT, Waypoints(PATH)).person is EXPERT


def _offset(out, t: float, nominal) -> np.ndarray:
    """The hand's horizontal offset from the script's point at time t (the script has arrived)."""
    return (out["pos"][np.searchsorted(out["t"], t)] - np.asarray(nominal, float))[:2]


def test_depth_is_judged_afresh_at_each_place_and_kept_for_the_descent_onto_it():
    above, down, other = (0.5, 0.2, 0.2), (0.5, 0.2, 0.05), (0.2, -0.5, 0.2)
    model = replace(QUIET, bias_per_m=-0.02, bias_spread_per_m=0.03)
    offsets = []
    for seed in range(30):
        out = _play(HumanOperator(replace(model, seed=seed), Waypoints([above, down, other], seconds=1.0)), 3.5)
        at_above, at_down, at_other = _offset(out, 1.2, above), _offset(out, 1.95, down), _offset(out, 3.45, other)
        # The descent keeps the judgement of the place it descends onto: no sideways step.
        np.testing.assert_allclose(at_down, at_above, atol=1e-9)
        # Radial: along the goal's direction from the body (the origin), its own size per metre.
        per_m = []
        for goal, off in ((above, at_above), (other, at_other)):
            radial = np.asarray(goal[:2])
            assert abs(radial[0] * off[1] - radial[1] * off[0]) < 1e-9
            per_m.append(float(np.dot(off, radial) / np.dot(radial, radial)))
        offsets.append(per_m)
    offsets = np.array(offsets)
    assert offsets.mean() == pytest.approx(-0.02, abs=0.012)
    assert offsets.std() == pytest.approx(0.03, rel=0.3)
    assert np.std(offsets[:, 0] - offsets[:, 1]) > 0.03  # two places, two judgements


def test_the_calibration_parameters_are_checked():
    with pytest.raises(ValueError, match="bias_spread_per_m must not be negative"):
        OperatorModel(bias_spread_per_m=-0.01)
    with pytest.raises(ValueError, match="person_spread must be between 0 and 1"):
        replace(NOVICE, person_spread=1.5)
