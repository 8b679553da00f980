"""Per-joint caps and braking: the limiter slows the arm, never lets it pass a cap or a limit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from telesim_gui.core.motion.joint_limiter import JointLimiter, braking_speed


def test_braking_speed_stops_within_the_distance():
    a, dt = 8.0, 0.002
    for distance in np.geomspace(1e-7, 1.0, 400):
        v, x = braking_speed(distance, a, dt), 0.0
        while v > 0:
            x += v * dt
            v = max(v - a * dt, 0.0)
        assert x <= distance + 1e-12


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=6, max_size=6), st.integers(0, 2**31 - 1))
def test_random_targets_never_break_a_cap(first_target, seed):
    from telesim_gui.core.config.registry import load_profile

    profile = load_profile("ur3_t42", deep=False).profile
    lim = JointLimiter(profile, 0.002)
    rng = np.random.default_rng(seed)
    q, v = np.array(profile.arm.home), np.zeros(6)
    target = np.array(first_target)
    for k in range(400):
        if k % 37 == 0:
            target = rng.uniform(-10, 10, 6)
        q_new, v_new = lim.step(q, v, target)
        assert np.all(q_new >= lim.lower - 1e-12) and np.all(q_new <= lim.upper + 1e-12)
        assert np.all(np.abs(v_new) <= lim.vmax + 1e-9)
        assert np.all(np.abs(v_new - v) <= lim.amax * lim.dt + 1e-9)
        q, v = q_new, v_new


def test_brake_keeps_direction_and_respects_acceleration():
    from telesim_gui.core.config.registry import load_profile

    profile = load_profile("ur3_t42", deep=False).profile
    lim = JointLimiter(profile, 0.002)
    q, v = np.array(profile.arm.home), np.array([1.0, -0.5, 0.25, 0.0, 0.1, -1.5])
    stop = lim.stop_point(q, v)
    direction = v / np.linalg.norm(v)
    while np.any(np.abs(v) > 1e-9):
        q_new, v_new = lim.brake(q, v)
        assert np.all(np.abs(v_new - v) <= lim.amax * lim.dt + 1e-9)
        if np.linalg.norm(v_new) > 1e-6:  # below that, rounding of (q_new - q) / dt
            assert np.allclose(v_new / np.linalg.norm(v_new), direction)
        q, v = q_new, v_new
    assert np.linalg.norm(q - stop) < 0.01  # it stopped where stop_point() said it would


def _ur3_limiter():
    from telesim_gui.core.config.registry import load_profile

    profile = load_profile("ur3_t42", deep=False).profile
    return profile, JointLimiter(profile, 0.002)


def _held_90hz(k: int, dt: float = 0.002) -> float:
    """The time of the tracker sample the limiter sees at cycle k (each held until the next)."""
    return int(k * dt * 90) / 90


def test_a_ramp_is_followed_closely_and_a_stop_gets_no_stale_feed_forward():
    profile, lim = _ur3_limiter()
    home = np.array(profile.arm.home)
    speed = np.array([0.3, -0.2, 0.25, 0.3, -0.3, 0.3])  # rad/s, within every cap
    q, v = home.copy(), np.zeros(6)
    lags = []
    for k in range(1000):  # 2 s of ramp, then the target stops
        t = _held_90hz(k)
        target = home + speed * min(t, 1.5)
        q, v = lim.step(q, v, target)
        if 0.5 < k * lim.dt < 1.5:
            lags.append(np.max(np.abs(home + speed * k * lim.dt - q)))  # behind the unsampled ramp
    assert max(lags) < 0.004  # a few mrad: the 90 Hz samples' own staircase is 3.3 mrad at 0.3 rad/s
    assert np.all(lim.v_ff == 0.0)  # stopped for 0.5 s: nothing fed forward
    assert np.allclose(q, home + speed * 1.5, atol=1e-9) and np.allclose(v, 0.0, atol=1e-9)  # settled on it


def test_a_jump_after_forget_target_is_not_read_as_velocity():
    profile, lim = _ur3_limiter()
    home = np.array(profile.arm.home)
    q, v = home.copy(), np.zeros(6)
    for k in range(100):
        q, v = lim.step(q, v, home + 0.3 * _held_90hz(k))
    lim.forget_target()
    far = home + np.array([0.5, 0.3, -0.4, 0.2, 0.3, -0.5])
    q, v = lim.step(q, v, far)
    assert np.all(lim.v_ff == 0.0)
    for _ in range(5):
        q, v = lim.step(q, v, far)
        assert np.all(lim.v_ff == 0.0)


def test_a_nan_target_flows_through_as_nan_and_the_other_joints_keep_their_caps():
    profile, lim = _ur3_limiter()
    q, v = np.array(profile.arm.home), np.array([0.5, -0.5, 0.2, 0.0, 0.1, -0.3])
    target = q + np.array([0.4, np.nan, -0.4, 0.1, 0.0, 1.0])
    q_new, v_new = lim.step(q, v, target)
    assert np.isnan(q_new[1]) and np.isnan(v_new[1])
    rest = [0, 2, 3, 4, 5]
    assert np.all(np.isfinite(q_new[rest]))
    assert np.all(np.abs(v_new[rest] - v[rest]) <= lim.amax[rest] * lim.dt + 1e-9)
    q_nan, _ = lim.step(q, v, np.full(6, np.nan))
    assert np.all(np.isnan(q_nan))


def test_when_the_caps_bind_every_joint_makes_the_same_share_of_its_change():
    """Clipped joint by joint, an arm asked for more than its caps breaks the motion its joints make
    together (the hand swings off the target's path, issue 17): a joint that alone could make its
    whole change of speed makes only the share the most constrained joint can make of its own."""
    profile, alone = _ur3_limiter()
    _, together = _ur3_limiter()
    q, v = np.array(profile.arm.home), np.zeros(6)
    near = q.copy()
    near[1] += 1e-5  # alone, joint 1 reaches 3.8 mrad/s this cycle: well within its cap
    change_alone = alone.step(q, v, near)[1]
    assert 0.0 < change_alone[1] < alone.amax[1] * alone.dt / 2
    assert np.all(change_alone[[0, 2, 3, 4, 5]] == 0.0)
    far = near.copy()
    far[0] += 1.0  # joint 0 wants its speed cap at once, and can gain only a·dt of it
    change = together.step(q, v, far)[1]
    share = together.amax[0] * together.dt / together.vmax[0]
    assert change[0] == pytest.approx(together.amax[0] * together.dt, rel=1e-12)
    assert change[1] == pytest.approx(share * change_alone[1], rel=1e-9)


def test_a_joint_braking_for_its_limit_keeps_its_whole_cap_whatever_the_others_need():
    profile, lim = _ur3_limiter()
    q, v = np.array(profile.arm.home), np.zeros(6)
    q[0] = lim.upper[0] - 0.2
    v[0] = float(braking_speed(0.2, lim.amax[0], lim.dt))  # on its braking curve: it must brake at its cap now
    target = q.copy()
    target[0] = lim.upper[0] + 1.0  # beyond its limit
    target[1] = lim.upper[1]  # far: joint 1 wants far more than its cap, so the share is small
    for _ in range(400):
        q_new, v_new = lim.step(q, v, target)
        assert q_new[0] <= lim.upper[0] + 1e-12
        assert np.all(np.abs(v_new - v) <= lim.amax * lim.dt + 1e-9)
        q, v = q_new, v_new
    assert abs(v[0]) < 1e-9 and q[0] > lim.upper[0] - 1e-3  # stopped at its limit, not short of it
