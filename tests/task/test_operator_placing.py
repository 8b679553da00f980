"""The simulated person's placing habits (core/task/operator_placing.py): a cube carried in lower
than the script carries it, the grip opening before the hand has stopped on a place, and the hand
heading off as it lifts away."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from telesim_gui.core.task.autopilot import AutopilotState
from telesim_gui.core.task.operator_model import EXPERT, NOVICE, HumanOperator, OperatorModel, Reach
from telesim_gui.core.task.operator_placing import CARRY_IN, FLOOR_MARGIN_M, LEAVE, SET_DOWN

RATE_HZ = 90.0
QUIET = OperatorModel(name="quiet")
ORN = np.array([1.0, 0.0, 0.0, 0.0])
HIGH, PLACE = np.array([0.5, 0.1, 0.2]), np.array([0.5, 0.1, 0.1])
UP = PLACE + [0.0, 0.0, 0.04]
NEXT = np.array([0.5, 0.4, 0.1])  # the next cube: +y of the place
T_DOWN, T_OPEN, T_UP = 0.1, 1.2, 1.8  # the set-down reach, the opening (0.4 s), the leave (1 s)


class SetDown:
    """A script that holds a cube: engages on the TCP, brings it down onto PLACE (a SET_DOWN
    reach, 1 s), opens the grip over 0.4 s, then leaves straight up (a LEAVE reach, 1 s);
    released whenever it is not allowed."""

    def __init__(self, toward=NEXT, room: float = 0.0):
        self.toward, self.room = toward, room
        self.reach: Reach | None = None
        self.seen: list[np.ndarray] = []

    def update_ideal(self, t, tcp, *, allowed=True, bound=True):
        self.seen.append(np.asarray(tcp[0], float).copy())
        if not allowed:
            return AutopilotState((np.asarray(tcp[0], float).copy(), ORN.copy()), 1.0, False)
        if t < T_DOWN:
            return AutopilotState((HIGH.copy(), ORN.copy()), 1.0, True)
        if t < T_UP and (self.reach is None or self.reach.purpose != SET_DOWN):
            self.reach = Reach(HIGH.copy(), PLACE.copy(), T_DOWN, 1.0, SET_DOWN, (0.0, 0.4), None, self.room)
        if t >= T_UP and self.reach.purpose != LEAVE:
            self.reach = Reach(PLACE.copy(), UP.copy(), T_UP, 1.0, LEAVE, None, self.toward)
        r = self.reach
        s = min(max((t - r.t0) / r.duration, 0.0), 1.0)
        s = s * s * s * (10 - 15 * s + 6 * s * s)
        grip = 1.0 - min(max((t - T_OPEN) / 0.4, 0.0), 1.0)
        return AutopilotState((r.start + s * (r.goal - r.start), ORN.copy()), grip, True)


def _play(player, seconds: float = 3.5):
    tcp = (HIGH.copy(), ORN.copy())
    out = {"t": [], "pos": [], "grip": []}
    for k in range(int(seconds * RATE_HZ)):
        t = k / RATE_HZ
        state = player.update(t, tcp) if isinstance(player, HumanOperator) else player.update_ideal(t, tcp)
        tcp = (state.hand[0].copy(), state.hand[1].copy())
        for key, value in (("t", t), ("pos", state.hand[0].copy()), ("grip", state.grip)):
            out[key].append(value)
    return {k: np.array(v) for k, v in out.items()}


def _opens_at(out) -> float:
    return float(out["t"][np.argmax(out["grip"] < 1.0)])


def test_the_grip_opens_before_the_hand_has_stopped_on_the_place():
    lead = 0.3
    played = _play(HumanOperator(replace(QUIET, release_lead_s=lead), SetDown()))
    ideal = _play(SetDown())
    # The opening starts `lead` before the set-down's end (the hand still coming down), at the
    # script's own rate, and it is open when the script's opening would have begun.
    assert _opens_at(played) == pytest.approx(T_DOWN + 1.0 - lead, abs=1.5 / RATE_HZ)
    assert _opens_at(ideal) == pytest.approx(T_OPEN, abs=1.5 / RATE_HZ)
    at = np.searchsorted(played["t"], _opens_at(played))
    assert played["pos"][at][2] - PLACE[2] > 1e-3  # still above the place, and moving down
    assert played["pos"][at + 1][2] < played["pos"][at][2]
    assert played["grip"][np.searchsorted(played["t"], T_DOWN + 1.0 - lead + 0.2)] == pytest.approx(0.5, abs=0.03)
    assert played["grip"][np.searchsorted(played["t"], T_OPEN)] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(played["pos"], ideal["pos"])  # the hand itself is the script's


def test_the_lead_is_drawn_per_set_down_and_never_past_the_reach():
    human = HumanOperator(replace(QUIET, release_lead_s=0.2, release_lead_spread_s=5.0, seed=2), SetDown())
    _play(human)
    assert len(human.placing.leads) == 1 and 0.0 <= human.placing.leads[0] <= 1.0


def test_leaving_heads_off_towards_the_next_cube_and_the_script_sees_straight_up():
    drift = 0.03
    script = SetDown()
    out = _play(HumanOperator(replace(QUIET, leave_drift_m=drift), script))
    end = out["pos"][np.searchsorted(out["t"], T_UP + 1.2)]
    np.testing.assert_allclose(end, UP + [0.0, drift, 0.0], atol=1e-9)  # +y: where NEXT is
    np.testing.assert_allclose(script.seen[-1], UP, atol=1e-9)  # the script believes it went straight up
    # Rising and heading off together: halfway up, it is halfway across.
    mid = out["pos"][np.searchsorted(out["t"], T_UP + 0.5)]
    assert mid[1] - PLACE[1] == pytest.approx(drift * (mid[2] - PLACE[2]) / 0.04, abs=1e-3)


def test_without_a_next_goal_the_hand_is_drawn_back_towards_the_body():
    out = _play(HumanOperator(replace(QUIET, leave_drift_m=0.02), SetDown(toward=None)))
    end = out["pos"][-1]
    towards_body = -PLACE[:2] / np.linalg.norm(PLACE[:2])  # the body is at the robot's base, (0, 0)
    np.testing.assert_allclose(end[:2], UP[:2] + 0.02 * towards_body, atol=1e-9)


def test_the_expert_sets_down_and_leaves_as_the_script_does():
    for model in (EXPERT, replace(NOVICE, release_lead_s=0.0, release_lead_spread_s=0.0, leave_drift_m=0.0,
                                          leave_drift_spread_m=0.0, carry_low_m=0.0, carry_low_spread_m=0.0,
                                          place_scatter_per_m=0.0, seed=4)):
        human = HumanOperator(model, SetDown(room=0.08))
        _play(human)
        assert human.placing.leads == [] and human.placing.drifts == human.placing.dips == []  # nothing drawn
        assert human.placing.scatters == []
    np.testing.assert_array_equal(_play(HumanOperator(EXPERT, SetDown()))["pos"], _play(SetDown())["pos"])


def test_a_release_of_the_clutch_forgets_the_opening_anticipated():
    human = HumanOperator(replace(QUIET, release_lead_s=0.5), SetDown())
    tcp = (HIGH.copy(), ORN.copy())
    for k in range(int(0.8 * RATE_HZ)):  # into the anticipated opening's window (from 0.6 s)
        human.update(k / RATE_HZ, tcp)
    assert human.placing._opening is not None
    human.update(0.8, tcp, allowed=False)
    assert human.placing._opening is None


@pytest.mark.parametrize("field, value", [("release_lead_s", -0.1), ("release_lead_s", 2.5),
                                          ("release_lead_spread_s", -0.1), ("leave_drift_m", 0.2),
                                          ("leave_drift_spread_m", -0.01), ("carry_low_m", -0.15),
                                          ("carry_low_spread_m", -0.01), ("place_scatter_per_m", -0.1)])
def test_the_placing_parameters_are_checked(field, value):
    with pytest.raises(ValueError, match=f"operator model 'quiet': .*{field}"):
        replace(QUIET, **{field: value})


class CarryIn:
    """A script carrying a cube across to 4 cm over its place (a CARRY_IN reach, 1.5 s, with
    `room` under the cube there), then down onto it (a SET_DOWN reach, 1 s)."""

    OVER, START = PLACE + [0.0, 0.0, 0.04], np.array([0.2, 0.3, 0.14])

    def __init__(self, room: float):
        self.room = room
        self.reach: Reach | None = None
        self.seen: list[np.ndarray] = []

    def update_ideal(self, t, tcp, *, allowed=True, bound=True):
        self.seen.append(np.asarray(tcp[0], float).copy())
        if t < 0.1:
            return AutopilotState((self.START.copy(), ORN.copy()), 1.0, True)
        if self.reach is None:
            self.reach = Reach(self.START.copy(), self.OVER.copy(), 0.1, 1.5, CARRY_IN, None, None, self.room)
        if t >= 1.7 and self.reach.purpose == CARRY_IN:
            self.reach = Reach(self.OVER.copy(), PLACE.copy(), 1.7, 1.0, SET_DOWN, (0.0, 0.4))
        r = self.reach
        s = min(max((t - r.t0) / r.duration, 0.0), 1.0)
        s = s * s * s * (10 - 15 * s + 6 * s * s)
        return AutopilotState((r.start + s * (r.goal - r.start), ORN.copy()), 1.0, True)


def _at(out, t: float) -> np.ndarray:
    return out["pos"][np.searchsorted(out["t"], t)]


def test_a_cube_is_carried_in_lower_and_set_down_where_the_script_meant():
    script = CarryIn(room=0.10)
    out = _play(HumanOperator(replace(QUIET, carry_low_m=0.05), script), 3.0)
    np.testing.assert_allclose(_at(out, 1.65), CarryIn.OVER - [0.0, 0.0, 0.05], atol=1e-9)  # 5 cm low over the place
    np.testing.assert_allclose(script.seen[int(1.65 * RATE_HZ)], CarryIn.OVER, atol=1e-9)  # believed over it
    np.testing.assert_allclose(out["pos"][-1], PLACE, atol=1e-9)  # and set down where it meant to


def test_never_carried_so_low_the_cube_meets_the_table():
    human = HumanOperator(replace(QUIET, carry_low_m=0.08), CarryIn(room=0.044))
    out = _play(human, 1.7)
    assert human.placing.dips == [pytest.approx(0.044 - FLOOR_MARGIN_M)]
    assert _at(out, 1.65)[2] == pytest.approx(CarryIn.OVER[2] - (0.044 - FLOOR_MARGIN_M), abs=1e-9)
    # Where the script does not say how much room there is, the cube comes in as it meant.
    human = HumanOperator(replace(QUIET, carry_low_m=0.08), CarryIn(room=0.0))
    np.testing.assert_allclose(_at(_play(human, 1.7), 1.65), CarryIn.OVER, atol=1e-9)


def test_a_seed_draws_how_low_the_person_carries_and_the_rest_of_the_person_as_before():
    people = [HumanOperator(replace(NOVICE, seed=s), CarryIn(0.1)).person for s in range(40)]
    factors = np.log([p.carry_low_m / NOVICE.carry_low_m for p in people])
    assert np.std(factors) == pytest.approx(NOVICE.person_spread, rel=0.3) and abs(np.mean(factors)) < 0.2
    # The carry height is drawn after the tremor and the depth bias: those are what they were.
    without = [HumanOperator(replace(NOVICE, carry_low_m=0.0, seed=s), CarryIn(0.1)).person for s in range(40)]
    assert [p.tremor_m for p in people] == [p.tremor_m for p in without]
    assert [p.bias_per_m for p in people] == [p.bias_per_m for p in without]


def test_set_down_off_the_place_by_more_the_higher_it_is_and_left_from_there():
    script = SetDown(room=0.08)
    human = HumanOperator(replace(QUIET, place_scatter_per_m=0.1, leave_drift_m=0.01, seed=3), script)
    out = _play(human)
    (ex, ey), = human.placing.scatters
    np.testing.assert_allclose(_at(out, T_OPEN), PLACE + [ex, ey, 0.0], atol=1e-9)  # let go there
    np.testing.assert_allclose(script.seen[int(T_OPEN * RATE_HZ)], PLACE, atol=1e-9)  # believed square
    # It leaves from where it let go (the error kept) and heads off, as it believes, straight up.
    np.testing.assert_allclose(out["pos"][-1], UP + [ex, ey + 0.01, 0.0], atol=1e-9)
    # The error's sd: this × the height it is let go at above the table, on each axis.
    draws = {room: np.array([_one_scatter(room, seed) for seed in range(60)]) for room in (0.04, 0.08)}
    assert np.std(draws[0.08]) == pytest.approx(0.1 * 0.08, rel=0.25)
    assert np.std(draws[0.04]) == pytest.approx(0.1 * 0.04, rel=0.25)


def _one_scatter(room: float, seed: int) -> tuple[float, float]:
    human = HumanOperator(replace(QUIET, place_scatter_per_m=0.1, seed=seed), SetDown(room=room))
    _play(human, 1.2)
    return human.placing.scatters[0]
