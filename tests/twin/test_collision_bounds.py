"""The collision check's travel bound: between queries a distance is assumed to shrink by at most
lever_rows · |Δq|. If that bound were wrong, a link could reach a plane or the table unasked."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.collision import QUERY_RANGE, CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def model(request):
    loaded = load_profile(request.param, deep=False)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    cm = CollisionModel(world, kin, disabled=disabled_pairs(loaded.profile, loaded.path.parent))
    yield cm
    world.close()


def _distances(cm, q):
    cm.world.set_arm(q)
    out = np.empty(len(cm.items))
    for i, (link, body, other, *_rest) in enumerate(cm.items):
        pts = p.getClosestPoints(cm.robot, body, 1.0, link, other, physicsClientId=cm.cid)
        out[i] = min((pt[8] for pt in pts), default=1.0)
    return out


def test_no_distance_shrinks_faster_than_its_lever_bound(model):
    rng = np.random.default_rng(11)
    lo, hi = model.kin.lower, model.kin.upper
    worst = -np.inf
    for _ in range(40):
        q1 = rng.uniform(lo, hi)
        q2 = np.clip(q1 + rng.normal(0, 0.05, size=q1.shape), lo, hi)
        d1, d2 = _distances(model, q1), _distances(model, q2)
        bound = model.lever_rows @ np.abs(q2 - q1)
        near = d1 < QUERY_RANGE  # within the range the check reads distances from
        shrink = (d1 - d2)[near] - bound[near]
        if shrink.size:
            worst = max(worst, float(shrink.max()))
    assert worst <= 1e-6, f"a distance shrank {worst * 1000:.2f} mm more than its bound allows"


def test_joints_moving_both_links_of_a_pair_do_not_count(model):
    robot_items = [i for i, it in enumerate(model.items) if it[1] == model.robot]
    assert robot_items, "the profile should have self pairs to check"
    first_joint_only = np.zeros(len(model.world.arm_indices))
    first_joint_only[0] = 1.0
    # Pairs of two links both below the first joint cannot change distance when only it turns.
    both_moving = [i for i in robot_items
                   if model.items[i][0] in model.moving and model.items[i][2] in model.moving]
    assert both_moving
    assert np.all(model.lever_rows[both_moving] @ first_joint_only == 0.0)


def test_a_cycle_asks_only_a_few_distances_while_the_arm_moves(model, monkeypatch):
    model.invalidate()
    home = model.kin.home
    counts, settled = [], []
    original, bounded = p.getClosestPoints, model._bounded
    calls = {"n": 0, "bounded": 0}

    def counting(*args, **kwargs):
        calls["n"] += 1
        return original(*args, **kwargs)

    def counting_bounds(i, travel):
        settles = bounded(i, travel)
        calls["bounded"] += settles
        return settles

    import telesim_gui.core.twin.collision as collision

    monkeypatch.setattr(collision.p, "getClosestPoints", counting)
    monkeypatch.setattr(model, "_bounded", counting_bounds)
    for k in range(400):
        q = home + 0.15 * np.sin(np.arange(len(home)) + k * 0.01)
        calls["n"] = calls["bounded"] = 0
        model.check(np.clip(q, model.kin.lower, model.kin.upper))
        counts.append(calls["n"])
        settled.append(calls["bounded"])
    # The first check looks at (nearly) everything: measured, or settled by its bound (most are).
    assert counts[0] + settled[0] >= len(model.items) * 0.5
    assert settled[0] > counts[0]
    steady = np.array(counts[50:])
    # Distances measured together must not all fall due together (the old behaviour: every
    # item at once, every ~100 cycles).
    assert steady.max() < len(model.items) / 4, f"{steady.max()} of {len(model.items)} distances in one cycle"


def test_a_plane_without_a_slow_band_is_asked_before_a_link_is_inside_its_margin(model, monkeypatch):
    """A distance not asked is known to be more than its recheck distance; for a plane that was its
    slow band, so a band of 0 let a link come within the plane's margin unasked (and be passed as
    safe). Checked without the refreshes, which only spread the load and guarantee nothing."""
    from telesim_gui.core.config.safety import SafetyPlane
    from telesim_gui.core.twin import collision

    monkeypatch.setattr(collision, "REFRESH_PER_CYCLE", 0)
    kin = model.kin
    tcp = kin.tcp_pose(kin.home)[0]
    plane = SafetyPlane(name="low shelf", point=[0.0, 0.0, float(tcp[2]) - 0.04], normal=[0.0, 0.0, 1.0],
                        slow_band=0.0)
    before = model.world.profile.safety.planes
    model.set_planes([plane])
    try:
        model.invalidate()
        plane_items = [i for i, it in enumerate(model.items) if it[5] is not None]
        # Down through the plane, 0.2 mm of TCP a check: the hand sinks towards it.
        target = tcp - np.array([0.0, 0.0, 0.08])
        q, inside = kin.home.copy(), 0
        for _ in range(400):
            verdict = model.check(q)
            model.world.set_arm(q)  # (check() sets PyBullet's joints only when it measures)
            truth = min(min((pt[8] for pt in p.getClosestPoints(model.robot, model.items[i][1], 1.0, model.items[i][0], -1,
                                                                physicsClientId=model.cid)), default=1.0)
                        for i in plane_items)
            if truth < collision.PLANE_MARGIN:
                inside += 1
                assert not verdict.safe, f"passed as safe {truth * 1000:.2f} mm from a plane"
            if not verdict.safe and truth < 0:
                break
            q = kin.solve(tcp + (target - tcp) * min(1.0, (_ + 1) / 400), kin.tcp_pose(kin.home)[1], seed=q,
                          iterations=20).q
        assert inside, "the path never came within the plane's margin: the test tested nothing"
    finally:
        model.set_planes(before)
        model.invalidate()
