"""The UR robot output (ur-rtde://, UrRtdeOutput) in a running session, against a UR controller
that lags, stops following, goes quiet and loses its link: the real driver and its servoJ thread
against the stand-in of ur_rtde's rtde_control / rtde_receive modules (tests/support/
fake_ur_rtde.py, with a stream that can stall in fake_ur_rtde_stream.py). The rules are
docs/safety.md's: a hold ends motion until a fresh engage, the twin takes the robot's joints
whenever the robot is not commanded (servoJ streams only while engaged), and the first command
after an engage starts from the robot. Every wait is bounded."""

from __future__ import annotations

import time

import numpy as np
import pytest

from telesim_gui.core.devices import registry
from telesim_gui.core.devices.ur import ur_rtde_output
from telesim_gui.core.devices.ur.ur_rtde_output import UrRtdeOutput
from telesim_gui.core.rig import robot_sync
from telesim_gui.core.rig.robot_sync import STALE_S
from telesim_gui.testing.fake_ur_rtde_stream import StreamingUrController, install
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

HOST = "10.0.0.5"
TURN = (0.0, 0.0, 0.005)  # a nudge's turn: half the default, kinder to a late servo period
SLOW = (0.0, 0.0, 0.002)  # within divergence_rad over STALE_S
CYCLE_MARGIN_S = 0.05  # a few cycles beyond a rule's time, measured where the session sends


@pytest.fixture
def controller():
    """A session as conftest's, its pose watchdog relaxed for a loaded machine (session_moves)."""
    c = open_session()
    yield c
    c.stop()


@pytest.fixture
def ur(controller, monkeypatch):
    """The stand-in UR controller, connected to the session and followed."""
    # The stand-in, as a UR does, refuses a servoJ step its joints could not follow in one period.
    # On a loaded 2-core machine the servo thread runs late (26 ms measured) and its next step
    # carries that much of the twin's motion: a protective stop these scenarios are not about
    # (the servo thread's own tests are tests/devices/test_ur_rtde_output.py).
    ctl = StreamingUrController(START, speed_limit=50.0)
    install(monkeypatch, ctl)
    monkeypatch.setattr(ur_rtde_output, "RECONNECT_EVERY_S", 0.05)
    # The stand-in's watchdog runs on this process's clock, which a loaded machine can stall past
    # 100 ms (as in tests/devices/test_ur_rtde_output.py).
    monkeypatch.setattr(ur_rtde_output, "WATCHDOG_MIN_HZ", 2.0)
    registry._cache.clear()  # listed afresh, now that the stand-in modules are importable
    controller.use_output(f"ur-rtde://{HOST}")
    assert wait(lambda: isinstance(controller.robot_output, UrRtdeOutput)
                and controller.pipeline.robot_hold == "")
    assert np.allclose(controller.pipeline.q, START, atol=1e-9)  # the twin starts from the robot
    yield ctl
    registry._cache.clear()


@pytest.fixture
def sends(controller, ur) -> SendLog:
    return SendLog(controller)


@pytest.fixture
def patient(monkeypatch):
    """For scenarios about something else than joint states' age (see test_ros_in_session)."""
    monkeypatch.setattr(robot_sync, "STALE_S", 1.5)
    monkeypatch.setattr(ur_rtde_output, "JOINTS_STALE_S", 1.5)


def servo_since(ctl, t: float = -np.inf) -> list[np.ndarray]:
    return [np.array(call.args[0]) for call in ctl.calls_named("servoJ") if call.t > t]


def _settings(c):
    return c.loaded.profile.outputs


@pytest.mark.usefixtures("patient")
def test_a_lagging_arm_is_followed_without_a_hold(controller, ur, sends):
    c = controller
    ur.tau = 0.1  # a long lookahead: the arm trails the servo target
    engage(c)
    start, since = ur.q_actual.copy(), time.monotonic()
    worst_lag, farthest, holds = 0.0, 0.0, set()

    def watch():
        nonlocal worst_lag, farthest
        q = ur.q_actual
        worst_lag = max(worst_lag, float(np.max(np.abs(c.pipeline.q - q))))
        farthest = max(farthest, float(np.max(np.abs(q - start))))
        holds.add(c.pipeline.robot_hold)
        return False

    move_until(c, watch, 1.0, TURN, leg_s=0.5)
    assert holds == {""} and c.status().engaged, c.robot_output.status().last_error
    assert all(s.engaged and not s.hold for s in sends.since(since))
    assert len(servo_since(ur, since)) > 100 and ur.fault is None  # streamed, and followed
    assert 0.01 < worst_lag < _settings(c).divergence_rad
    assert farthest > 0.05
    assert wait(lambda: np.max(np.abs(ur.q_actual - c.pipeline.q)) < 1e-4)
    assert c.status().engaged and c.robot_output.status().state == "connected", c.status().hold_reason


def _stuck_until_held(c, ur):
    """Engaged and turning, the arm stops following; the hold comes: (where it stuck, when the
    hold was seen)."""
    engage(c)
    move(c, 0.2, TURN)
    ur.tau = float("inf")  # it stops following (a brake, a reduced mode): the target runs away
    q_stuck = ur.q_actual.copy()
    assert move_until(c, lambda: "from the twin" in c.pipeline.robot_hold, 5.0, TURN), \
        c.status().hold_reason
    return q_stuck, time.monotonic()


@pytest.mark.usefixtures("patient")
def test_an_arm_that_stops_following_holds_and_waits_for_a_fresh_engage(controller, ur, sends):
    c = controller
    limit, window = _settings(c).divergence_rad, _settings(c).divergence_s
    q_stuck, _ = _stuck_until_held(c, ur)
    assert wait(lambda: not c.status().engaged)
    assert wait(lambda: c.pipeline.robot_hold == "")  # still for divergence_s: followed again
    sent = sends.since()
    apart = [s for s in sent if np.max(np.abs(s.q - q_stuck)) > limit]
    assert apart, "the twin never left the stuck arm"
    assert apart[-1].t - apart[0].t <= window + CYCLE_MARGIN_S  # held within divergence_s
    assert not [s for s in sent if s.hold]  # nothing went out under the hold
    assert not [s for s in sent if s.t > apart[-1].t and s.engaged]
    assert ur.calls_named("servoStop")[-1].t > apart[-1].t  # the stream stopped
    assert np.allclose(c.pipeline.q, q_stuck, atol=1e-9)  # the twin took the robot's joints

    ur.tau = 0.02  # it follows again: nothing to follow but where it is
    _nothing_moves_until_a_fresh_engage(c, ur, sends, q_stuck)


@pytest.mark.usefixtures("patient")
def test_the_stream_stops_when_the_arm_is_held(controller, ur):
    q_stuck, held_at = _stuck_until_held(controller, ur)
    time.sleep(0.3)
    # A servo period or two may already have read the last target when the hold came.
    late = [call for call in ur.calls_named("servoJ") if call.t > held_at + 0.02]
    if late:
        apart = np.degrees(np.max(np.abs(np.array(late[-1].args[0]) - q_stuck)))
        pytest.fail(f"{len(late)} servoJ over {late[-1].t - held_at:.2f} s after the hold, "
                    f"to a target {apart:.0f}° from the arm")


def test_joint_states_that_stop_hold_within_their_age(controller, ur, sends):
    c = controller
    engage(c)
    move(c, 0.2, SLOW)
    ur.quiet = True  # the RTDE output stream stalls; both sockets stay open
    # Slowly: within divergence_rad of the last joints heard, so what holds is their age.
    assert move_until(c, lambda: "no joint states" in c.pipeline.robot_hold, 2.0, SLOW, leg_s=0.5)
    assert wait(lambda: not c.status().engaged)
    n = len(sends)
    move(c, 0.3, SLOW)
    assert len(sends) == n  # nothing more went out while the stream was quiet
    assert sends.since()[-1].t - sends.last_heard() <= STALE_S + CYCLE_MARGIN_S

    ur.quiet = False
    assert wait(lambda: c.pipeline.robot_hold == "")
    q_real = ur.q_actual.copy()
    assert np.allclose(c.pipeline.q, q_real, atol=1e-6)
    _nothing_moves_until_a_fresh_engage(c, ur, sends, q_real)


@pytest.mark.parametrize("lost", [
    "both",  # both sockets go (a cable, a controller reboot)
    "receive",
])
def test_a_link_that_drops_and_comes_back_needs_a_fresh_engage(controller, ur, sends, lost):
    c = controller
    engage(c)
    move(c, 0.2, TURN)
    if lost == "both":
        ur.drop()
    else:
        ur.drop_receive()
    # The link itself holds (not the joint states' age, which would take STALE_S).
    assert move_until(c, lambda: f"{c.robot_output.name} is error: holding" in c.pipeline.robot_hold,
                      5.0, TURN)
    assert wait(lambda: not c.status().engaged)
    assert wait(lambda: ur.watchdog_stops)  # the controller stopped the arm by itself
    q_real = ur.q_actual.copy()
    move(c, 0.4, TURN)  # the operator goes on while the link is down
    n, back_at = len(sends), time.monotonic()
    ur.restore()
    assert wait(lambda: c.robot_output.status().state == "connected", 3.0), \
        c.robot_output.status().last_error
    assert c.robot_output.status().counts.get("reconnects") == 1
    assert wait(lambda: c.pipeline.robot_hold == "" and len(sends) > n)
    assert all(s.delivering for s in sends.since())  # nothing was handed over while it was down
    assert not servo_since(ur, back_at)  # no burst on return
    assert np.allclose(ur.q_actual, q_real, atol=1e-9)
    _nothing_moves_until_a_fresh_engage(c, ur, sends, q_real)


def _nothing_moves_until_a_fresh_engage(c, ur, sends, q_real) -> None:
    """With the device's engage still held and the hand moving, nothing is streamed; an engage
    starts again from the robot, within one cycle's cap, and the arm follows."""
    stops = len(ur.watchdog_stops)
    since = time.monotonic()
    move(c, 0.4, TURN, leg_s=None)  # the hand turns away: were it followed, a jump
    assert not c.status().engaged and not c.operator_enabled
    sent = sends.since(since)
    assert not [s for s in sent if s.engaged] and still([s.q for s in sent], q_real)
    assert not servo_since(ur, since)
    assert np.allclose(c.pipeline.q, q_real, atol=1e-9)  # the twin stays with the robot
    since = time.monotonic()
    engage(c)
    assert move_until(c, lambda: servo_since(ur, since), 5.0, TURN)
    first = servo_since(ur, since)[0]
    assert np.all(np.abs(first - q_real) <= cycle_cap(c) + 1e-9)  # from the robot, at rest
    assert move_until(c, lambda: np.max(np.abs(ur.q_actual - q_real)) > 0.02, 5.0, TURN), \
        c.robot_output.status()
    status = c.robot_output.status()
    assert status.state == "connected" and not status.counts.get("servoj_refused")
    assert len(ur.watchdog_stops) == stops
