"""The blend mode through the real pipeline and task twin on the UR3 (assist_rig.py): its weight
never exceeds max_blend, heading for a cube raises it and turning away lowers it, a wandering
path is judged afresh at a pause, the target never jumps, the operator still moves it, and a
disengage or the E-stop ends it in the same sample."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.bench.audit import CommandAudit
from tests.task.assist_rig import AssistRig, Hand, glide, tcp_cap_m

MAX_BLEND = 0.45


@pytest.fixture(scope="module")
def there_and_away():
    """To 6 cm above the right cube in 2.5 s, a second's pause there, then back towards home."""
    rig = AssistRig(f"blend?max_blend={MAX_BLEND}")
    right = rig.cube("right")
    above = right + (0.0, 0.0, 0.06)
    back = rig.home[0] + (-0.05, -0.05, 0.05)
    there, away = glide(rig.home[0], above, 0.05, 2.5), glide(above, back, 3.55, 2.5)
    rig.run(6.1, lambda t: Hand(there(t) if t < 3.55 else away(t)))
    yield rig, above
    rig.close()


def _weights(rig, t0, t1):
    return [c.state.weight for c in rig.samples() if t0 <= c.t < t1]


def test_the_weight_never_exceeds_max_blend_and_reaches_it_heading_for_the_cube(there_and_away):
    rig, _ = there_and_away
    weights = _weights(rig, 0.0, 10.0)
    assert max(weights) == pytest.approx(MAX_BLEND)  # capped by the protocol's setting, not 1
    assert all(0.0 <= w <= MAX_BLEND + 1e-12 for w in weights)
    on_the_way = [c.state for c in rig.samples() if 1.0 < c.t < 3.5]
    assert all(s.active and s.goal == "right" and s.phase == "blending" for s in on_the_way)
    assert rig.events[0].kind == "assist_start" and rig.events[0].goal == "right"


def test_turning_away_from_the_goal_lowers_the_weight_until_it_ends(there_and_away):
    rig, _ = there_and_away
    away = _weights(rig, 3.6, 6.1)
    assert away[0] == pytest.approx(MAX_BLEND, abs=0.02)
    assert all(b <= a + 1e-12 for a, b in zip(away, away[1:], strict=False))  # never rises on the way back
    assert away[-1] == 0.0
    assert [e.kind for e in rig.events] == ["assist_start", "assist_end"]
    assert rig.events[1].note == "the blend towards right faded out"


def test_the_target_never_jumps_and_the_operator_still_moves_it(there_and_away):
    rig, above = there_and_away
    audit = CommandAudit(rig.loaded, 500.0)
    try:
        cycles = [c for c in rig.cycles if c.target is not None]
        steps = [np.linalg.norm(b.target[0] - a.target[0]) for a, b in zip(cycles, cycles[1:], strict=False)]
        caps = [tcp_cap_m(audit, a.command.q) for a in cycles[:-1]]
        assert all(s <= cap for s, cap in zip(steps, caps, strict=True))
        assert rig.pipeline.counters.jumps == 0 and rig.pipeline.clutch.engaged
        report = audit.audit([c.command for c in rig.cycles])
        assert report.violations == 0, report.examples
    finally:
        audit.close()
    # Blended, the TCP target is (1 − w) of the operator's own and w of the goal: the hand moved
    # 27 cm, so the target moved at least (1 − max_blend) of that on its own account.
    start = next(c for c in rig.cycles if c.target is not None)
    at_pause = next(c for c in rig.cycles if c.t >= 3.5)
    hand_moved = np.linalg.norm(above - rig.home[0])
    assert np.linalg.norm(at_pause.target[0] - start.target[0]) > (1 - MAX_BLEND) * hand_moved


def test_after_a_detour_a_pause_lets_it_judge_the_path_afresh():
    rig = AssistRig("blend")
    try:
        towards_right = glide(rig.home[0], rig.cube("right") + (0, 0, 0.06), 0.05, 2.0)
        detour = rig.home[0] + (0.05, -0.05, 0.03)
        back = glide(rig.cube("right") + (0, 0, 0.06), detour, 2.05, 1.5)
        to_left = glide(detour, rig.cube("left") + (0, 0, 0.06), 4.0, 3.0)  # still 3.55–4.0
        rig.run(6.5, lambda t: Hand(towards_right(t) if t < 2.05 else back(t) if t < 4.0 else to_left(t)))
        starts = [e.goal for e in rig.events if e.kind == "assist_start"]
        assert starts == ["right", "left"]
        assert max(_weights(rig, 5.5, 6.5)) == pytest.approx(0.6)  # the default max_blend
    finally:
        rig.close()


@pytest.mark.parametrize("how, note", [("disengage", "disengaged"), ("estop", "E-stop")])
def test_a_disengage_or_the_estop_ends_it_in_the_same_sample(how, note):
    rig = AssistRig("blend")
    try:
        path = glide(rig.home[0], rig.cube("right") + (0, 0, 0.06), 0.05, 2.0)
        stopped = {"at": None}

        def hand(t):
            if stopped["at"] is None and rig.assistant.state.weight > 0.3:
                stopped["at"] = t
            gone = stopped["at"] is not None and t > stopped["at"]
            if how == "estop" and gone and not rig.estop_latched:
                rig.estop_latched = True
                rig.pipeline.estop()
            return Hand(path(t), engage=not (how == "disengage" and gone))

        rig.run(3.0, hand, until=lambda c: c.operator is not None and stopped["at"] is not None
                and c.t > stopped["at"])
        samples = rig.samples()
        assert samples[-2].state.active and not samples[-1].state.active and samples[-1].state.weight == 0.0
        assert (rig.events[-1].kind, rig.events[-1].note, rig.events[-1].t) == ("assist_end", note, samples[-1].t)
        assert np.allclose(samples[-1].emitted.position, samples[-2].emitted.position, atol=1e-12, rtol=0)
    finally:
        rig.close()


def test_a_goal_that_leaps_ends_the_blend_rather_than_drag_the_target_along():
    rig = AssistRig("blend")
    try:
        right = rig.cube("right")
        path = glide(rig.home[0], right + (0, 0, 0.06), 0.05, 2.0)
        moved = {"at": None}

        def hand(t):
            if moved["at"] is None and rig.assistant.state.weight > 0.3:
                moved["at"] = t
                rig.task.place_cube("right", right + (0.0, 0.08, 0.0))  # knocked 8 cm aside
            return Hand(path(t))

        rig.run(3.0, hand, until=lambda c: bool(rig.events) and rig.events[-1].kind == "assist_end")
        end = rig.events[-1]
        assert end.note == "right moved" and end.t - moved["at"] <= 0.06  # at the next reading of the goals
        samples = [c for c in rig.samples() if c.t >= moved["at"]]
        steps = [np.linalg.norm(b.emitted.position - a.emitted.position) for a, b in zip(samples, samples[1:], strict=False)]
        assert max(steps) < 0.005 and rig.pipeline.counters.jumps == 0
    finally:
        rig.close()


def test_a_hand_low_over_the_table_is_leaned_only_once_it_is_over_its_goal():
    """The blend of two safe poses need not be safe: a hand just above the table (fingertips
    1 cm over it, as right after a grasp) heading sideways for a cube is not leaned towards it
    until it is over it. Leaned on the way, the fingers met the table (Baxter's table plane held
    the arm: 4 holds in 2 minutes of blend). That the blend still leans a clear hand: the tests
    above."""
    rig = AssistRig("blend")
    try:
        right = rig.cube("right")
        helper = rig.assistant.helper
        low_z = right[2] + helper.targets.lift_m + 0.01  # below the table's clear height (0.4 of a side)
        aside = np.array([*(right[:2] + 0.6 * (rig.home[0][:2] - right[:2])), low_z])
        down, along = glide(rig.home[0], aside, 0.05, 2.0), glide(aside, (right[0], right[1], low_z), 3.5, 2.0)
        rig.run(6.5, lambda t: Hand(down(t) if t < 3.5 else along(t)))
        over = 0.5 * helper.targets.size
        leg = [c for c in rig.samples() if c.t >= 3.5]
        away = [c.state for c in leg if np.linalg.norm(c.operator.position[:2] - right[:2]) > over + 0.005]
        assert away and all(s.weight == 0.0 and not s.active for s in away)
        assert rig.pipeline.counters.holds == 0
    finally:
        rig.close()


def test_a_hand_beside_the_tower_lower_than_its_top_is_not_leaned_towards_it():
    """Leaned towards the tower from beside it, lower than its top, a held cube is swept into
    the top cube (the UR3's blend collapsed 28 towers where direct control collapsed 21): a hand
    clear of the bare table beside the tower is leaned only once it is clear of the tower's top."""
    from telesim_gui.core.task.assist.targets import TOWER, Goal

    rig = AssistRig("blend")
    try:
        layout, helper = rig.loaded.profile.task, rig.assistant.helper
        targets, size = helper.targets, layout.cube_size
        x, y = layout.target.xy
        for level, name in enumerate(("front", "left")):  # a tower of two
            rig.task.place_cube(name, (x, y, layout.table.top_z + size * (level + 0.5)))
        top = layout.table.top_z + 1.5 * size
        place = np.array([x, y, top + size + targets.lift_m])
        goal = Goal(TOWER, place - [0.0, 0.0, targets.lift_m], (place, rig.home[1]))
        tower_clear = top + targets.lift_m + helper.settings.approach_m
        beside = np.array([x + 0.15, y, tower_clear - 0.02])  # clear of the bare table, not of the tower
        assert beside[2] > targets.clear_height(beside, helper.settings.approach_m, TOWER)
        assert not helper._clear(beside, goal)
        assert helper._clear(beside + [0.0, 0.0, 0.03], goal)  # above the tower's clear height
        assert helper._clear(np.array([x, y, top + 0.01]), goal)  # over the goal: always
    finally:
        rig.close()


def test_a_cube_carried_in_lower_than_the_tower_top_is_lifted_over_it_not_pushed_into_it():
    """A held cube carried in towards a two-cube tower lower than its top (the novice's low carry,
    which shoves the top cube off): beside the tower the blend lifts the target straight up,
    never towards the tower; over it, it leans to the place pose (no higher than the release
    height: the descent is theirs), the change glided at the twin's own speed rather than a leap
    by the weight's share."""
    from telesim_gui.core.task.assist.targets import TOWER, Goal

    rig = AssistRig("blend")
    try:
        layout, helper = rig.loaded.profile.task, rig.assistant.helper
        targets, size, s = helper.targets, layout.cube_size, helper.settings
        x, y = layout.target.xy
        for level, name in enumerate(("front", "left")):
            rig.task.place_cube(name, (x, y, layout.table.top_z + size * (level + 0.5)))
        top = layout.table.top_z + 2.0 * size
        place = np.array([x, y, top + size / 2 + targets.lift_m])  # the held cube's centre on the top
        goal = Goal(TOWER, place - [0.0, 0.0, targets.lift_m], (place, rig.home[1]))
        targets.goals = lambda near, keep=None: {TOWER: goal}  # a cube in the hand: the one goal
        low_z = top + targets.lift_m - 0.005  # the held cube's centre 5 mm under the tower's top
        start, end = np.array([x + 0.25, y, low_z]), np.array([x, y, low_z])
        dt, out = 0.002, []
        for k in range(int(2.0 / dt)):
            t = k * dt
            hand = start + min(t / 1.6, 1.0) * (end - start)
            proposal = helper.step(t, (hand, rig.home[1]), None, 0.0, False, "")
            out.append((t, hand, proposal))
        beside = [(h, p) for _, h, p in out if p.active and np.linalg.norm(h[:2] - goal.point[:2]) > size]
        assert beside, "the blend never acted beside the tower"
        assert all(np.allclose(p.pose[0][:2], h[:2]) for h, p in beside)  # not leaned sideways
        assert max(p.pose[0][2] - h[2] for h, p in beside) > 0.5 * s.max_blend * (place[2] + s.approach_m - low_z)
        over = [(t, h, p) for t, h, p in out if p.active and np.linalg.norm(h[:2] - goal.point[:2]) < 0.01]
        _, hand, last = over[-1]  # over it the aim is the place pose at the height the hand allows
        assert last.pose[0][2] == pytest.approx(hand[2] + last.weight * (place[2] - hand[2]), abs=1e-6)
        poses = [p.pose[0] if p.active else h for _, h, p in out]
        steps = [np.linalg.norm(b - a) for a, b in zip(poses, poses[1:], strict=False)]
        hand_step = np.linalg.norm(end - start) / 1.6 * dt
        assert max(steps) <= hand_step + 2 * s.speed_m_s * dt + 1e-9
    finally:
        rig.close()
