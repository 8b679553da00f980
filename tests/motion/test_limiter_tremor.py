"""A still hand's tremor is not turned into arm acceleration (issue 17: cubes shaken out of the T42).

The hand is held still with a novice's tremor (1.5 mm RMS per axis, 6 Hz ± 30 %: the simulated
novice's figures) and sampled at 90 Hz; the real pipeline turns it into joint commands at 500 Hz.
Both the TCP target and the command's TCP are read as the slip model reads the held cube: at the
physics' 240 Hz, the second derivative of the least-squares parabola through the last 0.1 s
(grasp.HandAcceleration). The command may not shake the hand much more than the target does.
"""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.bench.audit import CommandAudit
from telesim_gui.core.task.grasp import ACCEL_WINDOW_S, HandAcceleration

from .conftest import sample

PHYSICS_HZ = 240.0
TREMOR_RMS_M, TREMOR_HZ, TREMOR_BAND = 0.0015, 6.0, 0.3
SETTLE_S = 1.0  # the clutch binds, the filters fill: judged from here on
# Joint positions of the UR3 in a novice's carry (seed 0, assisted_grasp, 22 s in), where the
# carry asked the elbow for 11-14 rad/s² against its cap of 8.
CARRY_Q = [-0.44, -2.11, -0.96, -1.64, 1.57, 1.99]


@pytest.fixture(scope="module")
def audit(ur3):
    a = CommandAudit(ur3, 500.0)
    yield a
    a.close()


def tremor(seed: int):
    """Band-limited noise per axis: six sinusoids in the band, phases and amplitudes drawn from
    `seed`, scaled to TREMOR_RMS_M (the simulated novice's Tremor)."""
    rng = np.random.default_rng(seed)
    freq = 2 * np.pi * TREMOR_HZ * rng.uniform(1 - TREMOR_BAND, 1 + TREMOR_BAND, (3, 6))
    phase = rng.uniform(0, 2 * np.pi, (3, 6))
    amp = rng.rayleigh(1.0, (3, 6))
    amp *= TREMOR_RMS_M / np.sqrt(np.sum(amp**2, axis=1, keepdims=True) / 2)
    return lambda t: np.sum(amp * np.sin(freq * t + phase), axis=1)


def peak_accelerations(pipeline, audit, seconds: float, seed: int) -> tuple[float, float]:
    """The largest fitted |a| (m/s²) of the TCP target and of the command's TCP, after SETTLE_S."""
    home_p, home_q = pipeline.kin.tcp_pose(pipeline.q)
    shake = tremor(seed)
    commands, targets, held = [], [], None
    for i in range(int(round(seconds / pipeline.dt))):
        t = i * pipeline.dt
        k = int(t * 90)  # a tracker's 90 Hz samples, each held until the next
        if held is None or held.t != k / 90:
            held = sample(k / 90, home_p + shake(k / 90), home_q)
        commands.append(pipeline.step(held, t))
        targets.append(pipeline.target[0].copy() if pipeline.target is not None else home_p)
    assert all(c.engaged and not c.hold_reason for c in commands[int(SETTLE_S / pipeline.dt):])
    n = int(round(ACCEL_WINDOW_S * PHYSICS_HZ))
    fit_target, fit_command = HandAcceleration(n, PHYSICS_HZ), HandAcceleration(n, PHYSICS_HZ)
    peak_target = peak_command = 0.0
    for j in range(int(seconds * PHYSICS_HZ)):  # each physics step takes the latest command
        k = min(int(j / PHYSICS_HZ / pipeline.dt + 1e-9), len(commands) - 1)
        fit_target.push(targets[k])
        fit_command.push(audit.tcp(commands[k].q)[0])
        if j / PHYSICS_HZ > SETTLE_S and fit_command.ready:
            peak_target = max(peak_target, float(np.linalg.norm(fit_target.value())))
            peak_command = max(peak_command, float(np.linalg.norm(fit_command.value())))
    return peak_target, peak_command


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("where", ["home", "carry"])
def test_a_still_hands_tremor_is_not_amplified_into_the_command(fresh, audit, where, seed):
    if where == "carry":
        assert fresh.adopt(CARRY_Q) is None
    target, command = peak_accelerations(fresh, audit, 6.0, seed)
    assert target > 1.0  # the tremor really shakes the target (a novice's is ~2 m/s²)
    # Clipped joint by joint, the caps broke the joints' coordinated motion: the command shook
    # the hand 2.5-3.3× as hard as the target here (these six cases); with one share of the caps
    # for every joint, 1.37-1.63×. What is left is the caps' own (a carry's elbow is asked for
    # more than its 8 rad/s²): without any feed-forward it is still up to 1.3×.
    assert command < 2.0 * target, (target, command)
