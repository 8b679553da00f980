"""The real-robot path, replayed hazard by hazard against a stand-in robot controller in the
controller's own process (docs/safety.md): the twin and the robot re-synced before any command,
stale joint states aged from their measurement, the autopilot kept off a real robot, caps checked
against the URDF, and the loop's state readable from any thread while it runs."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from telesim_gui.core.rig.robot_feed import START_TOLERANCE_RAD
from telesim_gui.core.teleop.commands import ApplyLimits
from telesim_gui.core.teleop.snapshot import take
from tests.support import standin_robot
from tests.support.standin_robot import StandInRobot


@pytest.fixture
def robot(controller, monkeypatch):
    """The controller with the stand-in robot connected and followed (the twin started from it)."""
    standin_robot.install(monkeypatch)
    controller.use_output("standin")
    assert _wait(lambda: StandInRobot.instances and controller.pipeline.robot_hold == ""
                 and len(StandInRobot.instances[-1].delivered) > 5)
    yield StandInRobot.instances[-1]
    from telesim_gui.core.devices import registry

    registry._cache.clear()


def _wait(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def _engage(c):
    # As an experimenter would: engage once the window shows nothing but "not engaged" (after an
    # E-stop reset the twin first re-syncs with the robot, and an edge during that hold is spent).
    assert _wait(lambda: not c.status().estopped and c.status().hold_reason in ("", "not engaged")), \
        c.status().hold_reason
    c.virtual.set_engage(False)
    time.sleep(0.05)
    c.set_engaged(True)
    c.virtual.set_engage(True)
    assert _wait(lambda: c.status().engaged), c.status().hold_reason


def _move_fast(c, seconds=0.3):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        c.virtual.nudge((0.004, 0.0, 0.0))
        time.sleep(0.01)


def _cycle_cap(c) -> np.ndarray:
    pl = c.pipeline
    return pl.safety.limiter.vmax * pl.profile.safety.speed_scale * pl.dt


def test_after_an_estop_the_first_command_starts_from_the_robot(controller, robot):
    c = controller
    _engage(c)
    _move_fast(c)
    robot.stuck = True  # the robot stops dead where it is when its output is stopped
    c.trip_estop("test")
    time.sleep(0.3)  # the twin would brake on for a while at the caps
    held = robot.q.copy()
    assert np.allclose(c.pipeline.q, held, atol=1e-9)  # it took the robot's position instead
    robot.stuck = False
    c.reset_estop()
    n = len(robot.delivered)
    _engage(c)
    assert _wait(lambda: len(robot.delivered) > n)
    first = next(q for t, q in robot.delivered[n:])
    assert np.all(np.abs(first - held) <= _cycle_cap(c) + 1e-9)


def test_a_disengage_while_moving_leaves_the_twin_where_the_robot_is(controller, robot, monkeypatch):
    c = controller
    monkeypatch.setattr(StandInRobot, "STREAMS_HOLDS", False)  # like servoJ: nothing while disengaged
    _engage(c)
    _move_fast(c)
    c.virtual.set_engage(False)  # let go mid-motion: the robot's own controller stops it
    assert _wait(lambda: not c.status().engaged)
    time.sleep(0.3)
    held = robot.q.copy()
    assert np.allclose(c.pipeline.q, held, atol=1e-9)
    n = len(robot.delivered)
    _engage(c)
    assert _wait(lambda: len(robot.delivered) > n)
    first = robot.delivered[n][1]
    assert np.all(np.abs(first - held) <= _cycle_cap(c) + 1e-9)
    assert START_TOLERANCE_RAD <= 0.05  # and a start further apart than GELLO's step is refused


def test_stale_joint_states_stop_the_commands_within_their_age(controller, robot):
    c = controller
    _engage(c)
    robot.silent = True
    quiet_since = time.monotonic()
    assert _wait(lambda: "no joint states" in c.pipeline.robot_hold)
    time.sleep(0.3)
    last_sent = robot.delivered[-1][0]
    # STALE_S = 0.5 s from the last measurement (before: the driver's 0.5 s, then 0.5 s more).
    assert last_sent - quiet_since <= 0.5 + 0.15


def test_a_hold_that_clears_needs_a_fresh_engage(controller, robot):
    c = controller
    _engage(c)
    robot.silent = True
    assert _wait(lambda: "no joint states" in c.pipeline.robot_hold)
    robot.silent = False  # the robot speaks again; the device's engage stayed on throughout
    assert _wait(lambda: c.pipeline.robot_hold == "")
    time.sleep(0.3)
    assert not c.status().engaged and not c.status().operator_enabled
    _engage(c)  # the experimenter engages again: only then


def test_the_autopilot_refuses_a_real_robot_unless_allowed(controller, robot):
    c = controller
    with pytest.raises(ValueError, match="the autopilot would drive a real robot"):
        c.use_source("autopilot")
    assert c.source_is_virtual
    c.use_source("autopilot", allow_real_robot=True)
    assert not c.source_is_virtual
    c.use_source("virtual")


def test_live_caps_above_the_urdf_are_refused(controller):
    c = controller
    results = []
    c.limits_applied.connect(results.append)
    raw = c.loaded.profile.model_dump(mode="python")
    raw["arm"]["joints"][0]["velocity"] = 21.5  # 2.15 meant
    profile = type(c.loaded.profile).model_validate(raw)  # the schema alone takes it
    c.post(ApplyLimits(profile))
    assert _wait(lambda: results)
    assert not results[0].applied and "URDF" in results[0].message
    assert c.pipeline.profile.arm.joints[0].velocity != 21.5


def test_every_status_field_reads_from_other_threads_while_the_loop_runs(controller):
    c = controller
    c.use_source("script:figure8")
    c.set_engaged(True)
    errors, stop = [], threading.Event()

    def read():
        try:
            while not stop.is_set():
                take(c, 0, 0)
                c.status()
                c.cycle_times(500)
                c.recording_status()
        except Exception as exc:  # noqa: BLE001 - what the test looks for
            errors.append(exc)

    readers = [threading.Thread(target=read) for _ in range(4)]
    for r in readers:
        r.start()
    time.sleep(3.0)
    stop.set()
    for r in readers:
        r.join(5)
    assert errors == [] and c.runner.error is None
    assert c.status().cycles > 500


# --- found in review (docs/safety.md, hazards 17–20) ----------------------------------------------
def test_a_link_that_comes_back_needs_a_fresh_engage_and_starts_from_the_robot(controller, robot):
    c = controller
    _engage(c)
    _move_fast(c, 0.2)
    robot._set_state("error", "the rosbridge dropped")  # as the ROS output's link going down
    _move_fast(c, 0.3)  # under STALE_S: the joint states still count as fresh
    assert _wait(lambda: not c.status().engaged and "holding" in c.status().hold_reason)
    held = robot.q.copy()
    assert np.allclose(c.pipeline.q, held, atol=1e-9)  # the twin stayed with the robot
    n = len(robot.delivered)
    robot._set_state("connected")  # the link is back by itself
    time.sleep(0.3)
    assert not c.status().engaged and not c.status().operator_enabled
    assert all(np.all(np.abs(q - held) <= _cycle_cap(c) + 1e-9) for _, q in robot.delivered[n:])


def test_the_gripper_does_not_move_while_the_arm_gets_nothing(controller, robot):
    c = controller
    _engage(c)
    robot._set_state("error", "the robot's controller stopped (protective stop)")
    time.sleep(0.1)
    before = c.gripper_output.status().position
    for grip in (0.3, 0.7, 1.0):
        c.virtual.set_grip(grip)
        time.sleep(0.1)
    assert c.gripper_output.status().position == pytest.approx(before, abs=1e-6)
    assert not c.status().engaged


def test_a_reset_that_comes_before_the_trip_was_acted_on_still_stops_everything(controller, robot):
    import multiprocessing as mp
    import sys

    from telesim_gui.core.teleop.estop import EStopLatch

    c = controller
    shared = mp.get_context("spawn").RawValue("Q", 0)
    latch = EStopLatch(shared)
    latch.on_trip(c.pipeline.estop)
    latch.on_trip(c.robot_output.stop)
    latch.on_trip(c._close_gate)
    _engage(c)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1.0)  # stands for a starved process: nothing else runs in between
    try:
        shared.value += 1  # the window's press …
        assert latch.reset(shared.value)  # … and its reset, taken first
    finally:
        sys.setswitchinterval(interval)
    assert robot.halts, "the trip's stops never ran"
    time.sleep(0.2)
    assert not c.status().engaged and not c.pipeline.operator_enabled


def test_engaging_while_latched_is_refused(controller):
    c = controller
    c.trip_estop()
    with pytest.raises(ValueError, match="E-stop is latched"):
        c.set_engaged(True)
    assert not c.pipeline.operator_enabled


def test_a_trip_that_lands_while_the_loop_resets_keeps_every_stop(controller, robot, monkeypatch):
    c = controller
    c.trip_estop("first press")
    assert _wait(lambda: robot.status().state == "stopped")
    reset = c.pipeline.reset_estop

    def preempted():
        c.estop.trip("a second press, just after the loop's check")  # the E-stop thread's work
        reset()

    monkeypatch.setattr(c.pipeline, "reset_estop", preempted)
    c.reset_estop()
    assert _wait(lambda: c.runner.inbox.empty())
    time.sleep(0.05)
    assert c.estop.latched and c.pipeline.estopped
    assert robot.status().state == "stopped" and c.gripper_output.status().state == "stopped"
