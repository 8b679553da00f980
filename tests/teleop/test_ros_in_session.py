"""The ROS robot output (ros://, RosRobotOutput) in a running session, against a ROS arm that
lags, stops following, goes quiet and loses its rosbridge: real websockets on loopback to the
rosbridge stand-in (telesim_gui/testing/rosbridge_server.py) and a stand-in arm behind it that takes
the forward_position_controller's commands and publishes sensor_msgs/JointState
(tests/support/ros_arm.py). The rules are docs/safety.md's: a hold ends motion until a fresh
engage, the twin takes the robot's joints whenever the robot is not commanded, and the first
command after an engage starts from the robot. Every wait is bounded."""

from __future__ import annotations

import time

import numpy as np
import pytest

from telesim_gui.core.devices.ros import bridge, robot_output
from telesim_gui.core.devices.ros.robot_output import RosRobotOutput
from telesim_gui.core.rig import robot_sync
from telesim_gui.core.rig.robot_sync import STALE_S
from telesim_gui.testing.rosbridge_server import RosbridgeServer
from tests.support.ros_arm import RosArm
from tests.support.send_log import SendLog
from tests.support.session_moves import (
    cycle_cap,
    engage,
    move,
    move_until,
    open_session,
    still,
    wait,
)
from tests.support.standin_robot import START

SLOW = (0.0, 0.0, 0.002)  # a nudge's turn for 0.2 rad/s: within divergence_rad over STALE_S
# A bound on a hold's time, measured where the session sends (SendLog), allows a few cycles
# beyond the rule: the loop runs at real-time priority where it can, and its sends are stamped
# on its own thread.
CYCLE_MARGIN_S = 0.05


@pytest.fixture
def controller():
    """A session as conftest's, its pose watchdog relaxed for a loaded machine (session_moves)."""
    c = open_session()
    yield c
    c.stop()


@pytest.fixture
def server(monkeypatch):
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.1)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.3)
    with RosbridgeServer() as srv:
        yield srv


@pytest.fixture
def arm(controller, server):
    """A ROS arm connected to the session and followed (the twin started from it)."""
    ros = controller.loaded.profile.outputs.ros
    robot = RosArm(server, controller.loaded.profile.arm.joint_names, START, ros.command_topic,
                   ros.joint_state_topic).start()
    controller.use_output(f"ros://127.0.0.1:{server.port}")
    assert wait(lambda: isinstance(controller.robot_output, RosRobotOutput)
                and controller.pipeline.robot_hold == "" and robot.commands)
    assert np.allclose(controller.pipeline.q, START, atol=1e-9)  # the twin starts from the robot
    yield robot
    robot.stop()


@pytest.fixture
def patient(monkeypatch):
    """For scenarios about something else than joint states' age: a loaded machine can stall
    the stand-in's publishing for longer than STALE_S, and that (rightly) holds the arm."""
    monkeypatch.setattr(robot_sync, "STALE_S", 1.5)
    monkeypatch.setattr(robot_output, "STALE_S", 1.5)


@pytest.fixture
def sends(controller, arm) -> SendLog:
    return SendLog(controller)


def _settings(c):
    return c.loaded.profile.outputs


@pytest.mark.usefixtures("patient")
def test_a_lagging_arm_is_followed_without_a_hold(controller, arm, sends):
    c = controller
    arm.time_constant_s = 0.08  # a sluggish servo loop: its joint states trail the command
    engage(c)
    start, since = np.array(arm.q), time.monotonic()
    worst_lag, farthest, holds = 0.0, 0.0, set()

    def watch():
        nonlocal worst_lag, farthest
        worst_lag = max(worst_lag, float(np.max(np.abs(c.pipeline.q - arm.q))))
        farthest = max(farthest, float(np.max(np.abs(arm.q - start))))
        holds.add(c.pipeline.robot_hold)
        return False

    move_until(c, watch, seconds=1.0, leg_s=0.5)
    assert holds == {""} and c.status().engaged
    sent = sends.since(since)
    assert len(sent) > 100 and all(s.engaged and not s.hold for s in sent)  # every cycle went out
    assert len(arm.commands_since(since)) > 20  # and reached the arm, at the output's rate
    assert 0.02 < worst_lag < _settings(c).divergence_rad  # it lagged, and stayed within divergence
    assert farthest > 0.1  # the arm swung …
    assert wait(lambda: np.max(np.abs(arm.q - c.pipeline.q)) < 1e-4)  # … and caught up with the twin
    assert c.status().engaged and c.pipeline.robot_hold == ""


@pytest.mark.usefixtures("patient")
def test_an_arm_that_stops_following_holds_and_waits_for_a_fresh_engage(controller, arm, sends):
    c = controller
    limit, window = _settings(c).divergence_rad, _settings(c).divergence_s
    engage(c)
    move(c, 0.2)
    arm.stuck = True  # a brake that did not release: it reports where it is, and stays there
    time.sleep(0.02)
    q_stuck = arm.q.copy()
    assert move_until(c, lambda: "from the twin" in c.pipeline.robot_hold, seconds=5.0)
    assert wait(lambda: not c.status().engaged)
    # Still for divergence_s, it is followed again: held where it is.
    assert wait(lambda: c.pipeline.robot_hold == "" and len(arm.commands)
                and still([arm.commands[-1][1]], q_stuck))
    sent = sends.since()
    apart = [s for s in sent if np.max(np.abs(s.q - q_stuck)) > limit]
    assert apart, "the twin never left the stuck arm"
    assert apart[-1].t - apart[0].t <= window + CYCLE_MARGIN_S  # held within divergence_s
    assert not [s for s in sent if s.hold]  # nothing went out under the hold …
    after = [s for s in sent if s.t > apart[-1].t]
    assert after[0].t - apart[-1].t >= window - 1e-3  # … which lasted divergence_s of stillness
    assert still([s.q for s in after], q_stuck)  # then: where the arm is
    last_apart = max(i for i, (_, q) in enumerate(arm.commands) if np.max(np.abs(q - q_stuck)) > limit)
    assert still([q for _, q in arm.commands[last_apart + 1:]], q_stuck)  # and so it got
    assert np.allclose(c.pipeline.q, q_stuck, atol=1e-9)  # the twin took the robot's joints

    arm.stuck = False
    _nothing_moves_until_a_fresh_engage(c, arm, sends, q_stuck)


def test_joint_states_that_stop_hold_within_their_age(controller, arm, sends):
    c = controller
    engage(c)
    move(c, 0.2, SLOW)
    arm.quiet = True
    # Slowly: the twin stays within divergence_rad of the last joint states heard, so what
    # holds is their age, not the gap.
    assert move_until(c, lambda: "no joint states" in c.pipeline.robot_hold, 5.0, SLOW, leg_s=0.5)
    assert wait(lambda: not c.status().engaged)
    n = len(sends)
    move(c, 0.3, SLOW)  # the hand goes on; the device's engage stays held
    assert len(sends) == n  # nothing more went out while the arm said nothing
    # Aged from when the last one arrived (the ROS driver's measurement), not from reading it.
    assert sends.since()[-1].t - sends.last_heard() <= STALE_S + CYCLE_MARGIN_S

    assert wait(arm.at_rest)
    q_real = arm.q.copy()
    arm.quiet = False
    assert wait(lambda: c.pipeline.robot_hold == "" and len(sends) > n)
    assert np.allclose(c.pipeline.q, q_real, atol=1e-9)  # the twin started again from the robot
    assert still([s.q for s in sends.since()[n:]], q_real)
    _nothing_moves_until_a_fresh_engage(c, arm, sends, q_real)


def test_a_bridge_that_goes_away_and_comes_back_needs_a_fresh_engage(controller, arm, server, sends):
    _bridge_outage(controller, arm, server, sends, down_s=STALE_S + 0.5)


@pytest.mark.usefixtures("patient")
def test_a_bridge_that_blinks_starts_again_from_where_the_arm_went(controller, arm, server, sends):
    # Back within STALE_S of the last joint state heard (here made longer than the reconnect can
    # take on a loaded machine, so that it always is): the states from before the outage still
    # count as fresh.
    arm.time_constant_s = 0.08  # it trails the command: when the link drops it is still moving
    _bridge_outage(controller, arm, server, sends, down_s=0.0)


def _bridge_outage(c, arm, server, sends, down_s: float) -> None:
    """The bridge goes away while the arm moves, and comes back after `down_s` (or as soon as
    the driver reconnects): held while down, then streaming from where the arm came to rest,
    and still nothing moves until a fresh engage."""
    topic = c.loaded.profile.outputs.ros.command_topic
    engage(c)
    move(c, 0.3, leg_s=None)
    server.stop()  # rosbridge went away: the websocket closes
    down_at = time.monotonic()
    # The link itself holds (not the joint states' age, which would take STALE_S).
    assert move_until(c, lambda: f"{c.robot_output.name} is error: holding" in c.pipeline.robot_hold,
                      seconds=5.0)
    assert wait(lambda: not c.status().engaged)
    n, before = len(sends), len(server.messages(topic))
    assert wait(lambda: len(arm.commands) == before)
    q_rest = arm.target.copy()  # the arm goes on to its last command, and stands there
    move(c, max(0.0, down_at + down_s - time.monotonic()), leg_s=None)  # the hand turns on
    server.start()  # back on the same port
    assert wait(lambda: c.robot_output.status().state == "connected")
    assert c.robot_output.status().counts.get("reconnects") == 1
    assert wait(lambda: c.pipeline.robot_hold == "" and len(sends) > n and len(arm.commands) > before)
    assert all(s.delivering for s in sends.since())  # nothing was handed over while it was down
    # No burst towards the hand, and none back to where the arm was last heard before the link
    # went: the twin streams from where the arm came to rest (as still as RobotSync asks).
    back = [s.q for s in sends.since()[n:]]
    worst = max(float(np.max(np.abs(q - q_rest))) for q in back)
    assert still(back, q_rest, atol=robot_sync.STILL_RAD), f"sent {np.degrees(worst):.1f}° from the arm"
    assert still([q for _, q in arm.commands[before:]], q_rest, atol=robot_sync.STILL_RAD)
    assert wait(arm.at_rest)
    _nothing_moves_until_a_fresh_engage(c, arm, sends, arm.q.copy())


def _nothing_moves_until_a_fresh_engage(c, arm, sends, q_real) -> None:
    """With the device's engage still held and the hand moving, nothing moves; an engage starts
    again from the robot, within one cycle's cap, and the arm follows."""
    since = time.monotonic()
    move(c, 0.4, leg_s=None)  # the hand turns away: were it followed, a jump
    assert not c.status().engaged and not c.operator_enabled
    sent = sends.since(since)
    assert not [s for s in sent if s.engaged] and still([s.q for s in sent], q_real)
    assert still(arm.commands_since(since), q_real)
    assert np.allclose(arm.q, q_real, atol=1e-9)
    since = time.monotonic()
    engage(c)
    assert move_until(c, lambda: [s for s in sends.since(since) if s.engaged], seconds=5.0)
    first = next(s for s in sends.since(since) if s.engaged)
    assert np.all(np.abs(first.q - q_real) <= cycle_cap(c) + 1e-9)  # from the robot, at rest
    assert move_until(c, lambda: np.max(np.abs(arm.q - q_real)) > 0.02, seconds=5.0)  # it follows
