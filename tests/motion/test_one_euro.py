"""One Euro pose filter: smooths jitter at rest, keeps up with fast moves, never flips a quaternion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from telesim_gui.core.config.profile import InputFilter
from telesim_gui.core.motion.one_euro import PoseFilter, slerp
from telesim_gui.core.twin.transforms import quat_multiply

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
RATE = 90.0  # a Vive tracker through SteamVR


def _about_z(angle: float) -> np.ndarray:
    return np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])


def test_constant_input_converges_to_the_constant():
    f = PoseFilter(InputFilter())
    f.filter(0.0, [0.0, 0.0, 0.0], IDENTITY)
    target_q = _about_z(1.0)
    for i in range(1, 900):
        x, q = f.filter(i / RATE, [0.3, -0.2, 0.1], target_q)
    assert x == pytest.approx([0.3, -0.2, 0.1], abs=1e-6)
    assert abs(float(q @ target_q)) == pytest.approx(1.0, abs=1e-9)


def test_first_sample_passes_through():
    x, q = PoseFilter(InputFilter()).filter(3.0, [0.1, 0.2, 0.3], _about_z(0.5))
    assert x == pytest.approx([0.1, 0.2, 0.3]) and q == pytest.approx(_about_z(0.5))


def test_jitter_at_rest_is_reduced_at_least_three_times():
    rng = np.random.default_rng(7)
    f = PoseFilter(InputFilter())  # the built-in profiles' parameters
    raw = np.array([0.3, 0.2, 0.1]) + rng.normal(0.0, 0.002, size=(900, 3))
    out = np.array([f.filter(i / RATE, p, IDENTITY)[0] for i, p in enumerate(raw)])
    settled = slice(90, None)  # after the first second
    assert (raw[settled].std(axis=0) / out[settled].std(axis=0) >= 3.0).all()


def _ramp_lag(beta: float, speed: float = 0.5) -> float:
    f = PoseFilter(InputFilter(min_cutoff=1.0, beta=beta))
    for i in range(180):
        t = i / RATE
        x, _ = f.filter(t, [speed * t, 0.0, 0.0], IDENTITY)
    return speed * t - x[0]


def test_fast_ramp_lag_shrinks_with_beta():
    lags = [_ramp_lag(beta) for beta in (0.0, 0.5, 2.0, 10.0)]
    assert all(a > b for a, b in zip(lags, lags[1:], strict=False))
    assert lags[-1] < 0.015  # 0.5 m/s tracked within 1.5 cm
    assert lags[0] > 0.07  # a plain 1 Hz low-pass would trail by v / (2π·1 Hz) ≈ 8 cm


def test_orientation_speed_raises_the_cutoff_too():
    def lag(beta):
        f = PoseFilter(InputFilter(beta=beta))
        for i in range(60):
            _, q = f.filter(i / RATE, np.zeros(3), _about_z(2.0 * i / RATE))  # 2 rad/s
        return 2 * math.acos(min(1.0, abs(float(q @ _about_z(2.0 * 59 / RATE)))))
    assert lag(50.0) < lag(0.0) / 3  # beta 50 per m/s is 5 per rad/s (ROTATION_LEVER_M)


def test_disabled_passes_through_unchanged():
    f = PoseFilter(InputFilter(enabled=False))
    p, q = np.array([0.1, 0.2, 0.3]), _about_z(0.3)
    f.filter(0.0, np.zeros(3), IDENTITY)
    assert f.filter(0.01, p, q) == (p, q)


def test_non_increasing_time_returns_the_previous_output():
    f = PoseFilter(InputFilter())
    f.filter(0.0, np.zeros(3), IDENTITY)
    before = f.filter(0.1, [0.1, 0.0, 0.0], _about_z(0.2))
    for t in (0.1, 0.05, math.nan):
        x, q = f.filter(t, [5.0, 5.0, 5.0], _about_z(2.0))
        assert x == pytest.approx(before[0]) and q == pytest.approx(before[1])


def test_bad_values_never_enter_the_state():
    f = PoseFilter(InputFilter())
    f.filter(0.0, np.zeros(3), IDENTITY)
    for bad_p, bad_q in (([math.nan, 0, 0], IDENTITY), (np.zeros(3), np.zeros(4)),
                         (np.zeros(3), [math.inf, 0, 0, 1])):
        x, q = f.filter(0.1, bad_p, bad_q)
        assert np.isfinite(x).all() and np.linalg.norm(q) == pytest.approx(1.0)
    x, _ = f.filter(0.2, [0.01, 0, 0], IDENTITY)
    assert np.isfinite(x).all()


def test_reset_starts_again_from_the_next_sample():
    f = PoseFilter(InputFilter())
    f.filter(0.0, np.zeros(3), IDENTITY)
    f.filter(0.1, np.zeros(3), IDENTITY)
    f.reset()
    x, _ = f.filter(0.0, [1.0, 1.0, 1.0], IDENTITY)  # earlier time is fine after a reset
    assert x == pytest.approx([1.0, 1.0, 1.0])


def test_outputs_are_copies():
    f = PoseFilter(InputFilter())
    x, q = f.filter(0.0, np.zeros(3), IDENTITY)
    x[:] = 9.0
    q[:] = 0.0
    x2, q2 = f.filter(0.01, np.zeros(3), IDENTITY)
    assert x2 == pytest.approx([0, 0, 0]) and q2 == pytest.approx(IDENTITY)


def test_orientation_stays_unit_and_never_flips_hemisphere():
    rng = np.random.default_rng(3)
    f = PoseFilter(InputFilter(beta=2.0))
    q_true = IDENTITY.copy()
    previous = None
    for i in range(600):
        # a random walk of about 2 rad/s plus jitter, sent as q or −q at random (both are valid)
        step = rng.normal(0.0, 0.02, size=3)
        q_true = quat_multiply(q_true, np.array([*step, 1.0]) / math.sqrt(1 + step @ step))
        sent = q_true * (1 if rng.random() < 0.5 else -1)
        _, q = f.filter(i / RATE, np.zeros(3), sent)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
        if previous is not None:
            assert float(q @ previous) > 0.9  # consecutive outputs are close, same hemisphere
        previous = q
    assert 2 * math.acos(min(1.0, abs(float(q @ q_true)))) < 0.2  # and it still follows


def test_slerp_endpoints_and_midpoint():
    a, b = IDENTITY, _about_z(1.0)
    assert slerp(a, b, 0.0) == pytest.approx(a)
    assert slerp(a, b, 1.0) == pytest.approx(b)
    assert slerp(a, b, 0.5) == pytest.approx(_about_z(0.5))
