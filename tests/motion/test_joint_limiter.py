"""Per-joint caps and braking: the limiter slows the arm, never lets it pass a cap or a limit."""

from __future__ import annotations

import numpy as np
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
