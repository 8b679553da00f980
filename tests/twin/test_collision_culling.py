"""The collision check's bounds (collision_culling.py, link_boxes.py) settle most of its distances
without PyBullet and change no verdict: on random walks and on paths into the table, the planes
and the robot itself, every check gives what measuring every due distance gives (safe, reason,
plane distance, bit for bit), and no bound is ever above the distance PyBullet measures."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def models(request):
    """(bounded, measuring): the same robot on two worlds, the second with its bounds taken away."""
    loaded = load_profile(request.param, deep=False)
    out, worlds = [], []
    for _ in range(2):
        world = TwinWorld(loaded.profile, loaded.urdf_path)
        worlds.append(world)
        out.append(CollisionModel(world, ArmKinematics(world), disabled=disabled_pairs(loaded.profile, loaded.path.parent)))
    out[1].bounds = None
    yield out
    for world in worlds:
        world.close()


def _paths(model, seed: int):
    """Configurations (with gripper commands) in order: random walks, and straight TCP moves from
    home down through the table and back through the base's plane (near contact, then inside)."""
    kin, g = model.kin, model.world.profile.gripper
    rng = np.random.default_rng(seed)
    for start in range(4):
        q = rng.uniform(kin.lower, kin.upper) if start % 2 else kin.home.copy()
        for _ in range(150):
            q = np.clip(q + rng.normal(0.0, 0.03, size=q.shape), kin.lower, kin.upper)
            yield q, float(rng.uniform(g.command_min, g.command_max))
    home_p, home_q = kin.tcp_pose(kin.home)
    table_z = model.world.profile.task.table.top_z
    for goal in (home_p + [0.05, 0.0, table_z - 0.04 - home_p[2]], home_p + [0.0, -0.6, -0.1]):
        q = kin.home.copy()
        for s in np.linspace(0.0, 1.0, 200):
            q = kin.solve(home_p + s * (goal - home_p), home_q, seed=q, iterations=20).q
            yield q, g.command_min if s < 0.5 else g.command_max


def test_no_bound_is_above_the_distance_pybullet_measures(models):
    """Every stage of every bound (asked for more than any distance, so all of them are worked
    out), each along the direction measured a few steps before, as the check would have it."""
    model = models[0]
    bounds = model.bounds
    bounds.directions.clear()
    worst, near, along = -np.inf, 0, 0
    for q, command in list(_paths(model, 1))[::3]:
        model.world.set_arm_and_gripper(q, command)
        bounds.start(q.tolist(), command)
        for i, (link, body, other, *_rest) in enumerate(model.items):
            pts = p.getClosestPoints(model.robot, body, 1.0, link, other, physicsClientId=model.cid)
            distance = min((pt[8] for pt in pts), default=1.0)
            bound = bounds.bound(i, np.inf)
            near += distance < 0.02
            along += i in bounds.directions
            if bound > 0.0 and distance < 1.0:  # (positive: only a bound above a margin settles anything)
                worst = max(worst, bound - distance)
            if pts:
                bounds.measured(i, min(pts, key=lambda pt: pt[8])[7])
    assert near > 50, "the paths should come near contact"
    assert along > 1000, "the bounds along measured directions should be tested"
    assert worst <= 0.0, f"a bound {worst * 1000:.3f} mm above the measured distance"


def test_the_verdicts_are_those_of_measuring_every_due_distance(models, monkeypatch):
    bounded, measuring = models
    settled = {"n": 0}
    original = bounded._bounded

    def counting(i, travel):
        settles = original(i, travel)
        settled["n"] += settles
        return settles

    monkeypatch.setattr(bounded, "_bounded", counting)
    for model in models:
        model.invalidate()
    holds = inside_band = 0
    for k, (q, command) in enumerate(_paths(bounded, 2)):
        got, want = bounded.check(q, command), measuring.check(q, command)
        assert (got.safe, got.reason, got.plane_distance) == (want.safe, want.reason, want.plane_distance), k
        holds += not want.safe
        inside_band += want.safe and want.plane_distance < 1.0
    assert holds > 20 and inside_band > 20, (holds, inside_band)  # the paths tested something
    assert settled["n"] > 1000


def test_every_moving_links_box_is_bullets_own(models):
    """Recovered from the sampled AABBs, each gives them all back (else a looser box is taken)."""
    boxes = models[0].bounds.boxes
    assert boxes.moving and set(boxes.recovered) == set(boxes.moving)
