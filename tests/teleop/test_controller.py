"""The teleoperation session without a window: virtual controller, E-stop, home, live limits."""

from __future__ import annotations

import time

import numpy as np
import pytest

from telesim_gui.core.teleop.commands import ApplyLimits, GoHome


def wait_for(predicate, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return False



def test_the_virtual_controller_moves_the_twin_tcp(controller):
    c = controller
    assert wait_for(lambda: c.latest.get() is not None)
    start_q = c.latest.get().q.copy()
    c.set_engaged(True)
    assert wait_for(lambda: c.latest.get().engaged)
    for _ in range(5):  # 1 cm steps: one 5 cm step would be a tracking jump (and let go)
        c.virtual.nudge((0.0, 0.0, 0.01))
        time.sleep(0.05)
    assert wait_for(lambda: np.linalg.norm(c.latest.get().q - start_q) > 0.05)
    time.sleep(1.0)
    # The audit's own FK (not the pipeline's) says the TCP rose by the 5 cm asked.
    from telesim_gui.core.bench.audit import CommandAudit
    audit = CommandAudit(c.loaded, 500.0)
    try:
        z0 = audit.tcp(start_q)[0][2]
        z1 = audit.tcp(c.latest.get().q)[0][2]
    finally:
        audit.close()
    assert z1 - z0 == pytest.approx(0.05, abs=0.003)


def test_estop_stops_every_output_and_nothing_leaves_while_latched(controller):
    c = controller
    c.set_engaged(True)
    assert wait_for(lambda: c.robot_output.status().sent > 50)
    c.trip_estop()
    assert c.robot_output.status().state == "stopped"
    assert c.gripper_output.status().state == "stopped"
    sent = c.robot_output.status().sent
    c.virtual.nudge((0.0, 0.0, 0.05))
    time.sleep(0.5)
    assert c.robot_output.status().sent == sent  # not one command more
    assert c.latest.get().hold_reason == "E-stop" and not c.latest.get().engaged
    c.reset_estop()
    assert wait_for(lambda: c.robot_output.status().sent > sent)
    # Released, but the clutch needs a fresh press: the arm holds.
    time.sleep(0.2)
    assert c.latest.get().hold_reason != ""


def test_home_drives_back_within_the_caps(controller):
    c = controller
    commands = []
    c.runner.sinks.append(commands.append)
    c.set_engaged(True)
    assert wait_for(lambda: c.latest.get() is not None and c.latest.get().engaged)
    for _ in range(4):
        c.virtual.nudge((0.01, 0.0, 0.01))
        time.sleep(0.05)
    assert wait_for(lambda: np.abs(c.latest.get().q - c.pipeline.kin.home).max() > 0.02)
    c.set_engaged(False)
    c.post(GoHome())
    assert wait_for(lambda: not c.pipeline.homing and np.allclose(c.latest.get().q, c.pipeline.kin.home, atol=1e-4),
                    timeout=10)
    q = np.array([cmd.q for cmd in commands])
    caps = np.array([j.velocity for j in c.loaded.profile.arm.joints]) * c.pipeline.dt
    assert np.all(np.abs(np.diff(q, axis=0)) <= caps * (1 + 1e-6) + 1e-12)


def test_new_limits_apply_to_the_running_pipeline(controller):
    c = controller
    results = []
    c.limits_applied.connect(results.append)
    slow = c.loaded.profile.model_copy(deep=True)
    slow.safety.speed_scale = 0.25
    c.post(ApplyLimits(slow))
    assert wait_for(lambda: results)
    assert results[0].applied
    assert c.pipeline.safety.limiter.speed_scale == 0.25
    # A joint limit that excludes where the arm is now is refused, not jumped to.
    bad = c.loaded.profile.model_copy(deep=True)
    home0 = c.pipeline.q[0]
    bad.arm.joints[0].lower = home0 + 0.5
    bad.arm.joints[0].upper = home0 + 1.0
    c.post(ApplyLimits(bad))
    assert wait_for(lambda: len(results) == 2)
    assert not results[1].applied and bad.arm.joints[0].name in results[1].message
