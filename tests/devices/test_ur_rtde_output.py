"""UR robot over RTDE: the servoJ stream against telesim_gui/testing/fake_ur_rtde.py, a stand-in for
ur_rtde's rtde_control / rtde_receive modules.

What these tests cannot check — that a real controller accepts the stream (servoJ timing, its
protective stops, the control script upload, its RTDE watchdog) — needs a real controller: URSim
or a robot, e.g. `telesim-gui --output ur-rtde://<URSim address>`. Every wait here is bounded.
"""

from __future__ import annotations

import importlib.util
import threading
import time

import numpy as np
import pytest

from telesim_gui.core.config.outputs import UrRtdeSettings
from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.registry import open_driver
from telesim_gui.core.devices.ur import ur_rtde_output
from telesim_gui.core.devices.ur.ur_rtde_output import UrRtdeOutput
from telesim_gui.core.messages.command import GripperCommand, JointCommand
from telesim_gui.testing.fake_ur_rtde import FakeUrController, install

HOST = "10.0.0.5"
DOCUMENTED_WATCHDOG_HZ = 10.0  # the robot stops within 100 ms of the last kick


def wait_until(condition, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()


class Pipeline:
    """Sends a JointCommand every 2 ms, as the 500 Hz pipeline does; tests flip `engaged`."""

    def __init__(self, output: UrRtdeOutput, q) -> None:
        self.output, self.q, self.engaged = output, np.array(q, dtype=float), False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t = 0.0
        while not self._stop.wait(0.002):
            t += 0.002
            self.output.send(JointCommand(t, self.q.copy(), self.engaged, GripperCommand(0.0, 100.0)))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(1.0)


@pytest.fixture
def profile():
    return load_profile("ur3_t42", deep=False).profile


@pytest.fixture
def controller(monkeypatch, profile):
    ctl = FakeUrController(profile.arm.home)
    install(monkeypatch, ctl)
    monkeypatch.setattr(ur_rtde_output, "RECONNECT_EVERY_S", 0.05)
    # The stand-in's watchdog runs on this process's clock, which a loaded test machine can stall
    # past 100 ms: tests of other things allow 500 ms; the watchdog's own put 10 Hz back.
    monkeypatch.setattr(ur_rtde_output, "WATCHDOG_MIN_HZ", 2.0)
    return ctl


@pytest.fixture
def documented_watchdog(controller, monkeypatch):
    monkeypatch.setattr(ur_rtde_output, "WATCHDOG_MIN_HZ", DOCUMENTED_WATCHDOG_HZ)


@pytest.fixture
def rig(controller, profile):
    """A connected output fed by a pipeline; closed after the test."""
    made = []

    def make(spec=f"ur-rtde://{HOST}", prof=None):
        prof = prof or profile
        out = UrRtdeOutput.create(UrRtdeOutput.parse_spec(spec), DriverContext(prof))
        out.connect()
        assert wait_until(lambda: out.status().state == "connected")
        feed = Pipeline(out, prof.arm.home)
        made.append((out, feed))
        return out, feed

    yield make
    for out, feed in made:
        feed.stop()
        out.close()


def with_ur_settings(profile, **settings):
    outputs = profile.outputs.model_copy(update={"ur_rtde": UrRtdeSettings(**settings)})
    return profile.model_copy(update={"outputs": outputs})


def servo_count(ctl) -> int:
    return len(ctl.calls_named("servoJ"))


def test_the_stream_uses_the_profiles_rate_lookahead_and_gain(rig, controller, profile):
    prof = with_ur_settings(profile, frequency_hz=125, lookahead_time_s=0.05, gain=600)
    out, feed = rig(prof=prof)
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 20)
    assert controller.calls_named("RTDEControlInterface")[0].args == (HOST, 125.0)
    assert controller.calls_named("RTDEReceiveInterface")[0].args == (HOST, 125.0)
    for call in controller.calls_named("servoJ"):
        q, speed, acceleration, dt, lookahead, gain = call.args
        assert len(q) == 6 and dt == pytest.approx(1 / 125)
        assert (lookahead, gain) == (pytest.approx(0.05), pytest.approx(600))


def test_the_spec_overrides_the_profile(rig, controller):
    out, feed = rig(f"ur-rtde://{HOST}?frequency=250&lookahead=0.1&gain=300")
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 5)
    _, _, _, dt, lookahead, gain = controller.calls_named("servoJ")[-1].args
    assert (dt, lookahead, gain) == (pytest.approx(1 / 250), pytest.approx(0.1), pytest.approx(300))
    assert out.parameters() == {"host": HOST, "frequency": 250, "lookahead": 0.1, "gain": 300.0}


def test_servoj_goes_out_once_per_controller_period_and_never_faster(rig, controller):
    out, feed = rig()  # 500 Hz from the profile; the pipeline sends at about the same rate
    feed.engaged = True
    start = time.monotonic()
    assert wait_until(lambda: servo_count(controller) >= 100)
    elapsed = time.monotonic() - start
    # waitPeriod paces the loop: never more servoJ than periods elapsed (slower is allowed).
    assert servo_count(controller) <= 500 * elapsed + 5
    assert set(controller.names()) >= {"servoJ"}


def test_the_latest_command_is_what_is_streamed(rig, controller, profile):
    out, feed = rig()
    feed.engaged = True
    target = np.array(profile.arm.home) + 0.001
    feed.q = target
    def streamed():
        calls = controller.calls_named("servoJ")
        return bool(calls) and np.allclose(calls[-1].args[0], target)

    assert wait_until(streamed)


def test_disengaging_stops_the_servo_and_a_new_engage_restarts_it(rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    feed.engaged = False
    assert wait_until(lambda: controller.calls_named("servoStop"))
    stopped_at = controller.calls_named("servoStop")[0].t
    time.sleep(0.05)  # 25 periods at 500 Hz in which nothing may be streamed
    assert not [c for c in controller.calls_named("servoJ") if c.t > stopped_at]
    assert len(controller.calls_named("servoStop")) == 1  # one stop, not one per period
    feed.engaged = True
    assert wait_until(lambda: [c for c in controller.calls_named("servoJ") if c.t > stopped_at])
    assert out.status().state == "connected"


def test_the_estop_stops_the_servo_and_resume_waits_for_a_new_engage(rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    out.stop()
    assert out.status().state == "stopped"
    assert wait_until(lambda: controller.calls_named("servoStop"))
    stopped_at = controller.calls_named("servoStop")[0].t
    out.resume()
    time.sleep(0.05)  # still engaged, but the operator has not engaged again since the E-stop
    assert not [c for c in controller.calls_named("servoJ") if c.t > stopped_at]
    feed.engaged = False
    time.sleep(0.02)
    feed.engaged = True
    assert wait_until(lambda: [c for c in controller.calls_named("servoJ") if c.t > stopped_at])


def test_close_stops_the_servo_and_the_script(rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    feed.stop()
    out.close()
    names = controller.names()
    last_servo = max(i for i, n in enumerate(names) if n == "servoJ")
    after = names[last_servo + 1:]
    assert "servoStop" in after and "stopScript" in after
    assert after.index("servoStop") < after.index("stopScript")
    assert out.status().state == "disconnected"
    assert out.reported_joints() is None
    # Stopping the script removed the watchdog: a clean close is not a watchdog stop later.
    assert controller.watchdog_hz is None and not controller.watchdog_stops


def test_reported_joints_follow_the_robot(rig, controller, profile):
    out, feed = rig()
    assert wait_until(lambda: out.reported_joints() is not None)
    np.testing.assert_allclose(out.reported_joints(), profile.arm.home, atol=1e-9)
    feed.engaged = True
    target = np.array(profile.arm.home) + 0.002
    feed.q = target
    assert wait_until(lambda: np.allclose(out.reported_joints(), target, atol=1e-5))


def test_reported_joints_go_stale_when_the_link_is_lost(rig, controller, monkeypatch):
    monkeypatch.setattr(ur_rtde_output, "JOINTS_STALE_S", 0.05)
    out, feed = rig()
    assert wait_until(lambda: out.reported_joints() is not None)
    controller.drop()
    assert wait_until(lambda: out.reported_joints() is None)


def test_a_refused_connection_is_one_clear_error_and_send_never_blocks(controller, profile):
    controller.refuse_with = "connect: Connection refused"
    out = UrRtdeOutput(HOST)
    out.connect()
    assert wait_until(lambda: out.status().state == "error")
    status = out.status()
    assert HOST in status.last_error and "Connection refused" in status.last_error
    assert "Traceback" not in status.last_error
    out.send(JointCommand(0.0, np.array(profile.arm.home), True, GripperCommand(0.0, 100.0)))
    time.sleep(0.05)
    assert len(controller.calls_named("RTDEReceiveInterface")) == 1  # no retry storm
    assert out.reported_joints() is None
    out.close()
    assert out.status().state == "error"  # closing does not hide why it failed


def test_a_lost_connection_reconnects_and_streams_only_after_a_new_engage(rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    controller.drop()
    assert wait_until(lambda: out.status().state == "error")
    assert HOST in out.status().last_error
    controller.restore()
    assert wait_until(lambda: out.status().state == "connected")
    assert out.status().counts.get("reconnects") == 1
    back_at = controller.calls_named("control.reconnect")[-1].t
    time.sleep(0.05)
    assert not [c for c in controller.calls_named("servoJ") if c.t > back_at]
    feed.engaged = False
    time.sleep(0.02)
    feed.engaged = True
    assert wait_until(lambda: [c for c in controller.calls_named("servoJ") if c.t > back_at])
    # The reconnected script was given its watchdog again before anything was streamed.
    rearmed = [c for c in controller.calls_named("setWatchdog") if c.t >= back_at]
    first_servo = min(c.t for c in controller.calls_named("servoJ") if c.t > back_at)
    assert rearmed and rearmed[0].t < first_servo


def test_an_estop_while_reconnecting_still_holds_after_the_link_returns(rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    controller.drop()
    assert wait_until(lambda: out.status().state == "error")
    out.stop()
    controller.restore()
    assert wait_until(lambda: out.status().counts.get("reconnects") == 1)
    assert out.status().state == "stopped"
    out.resume()
    assert out.status().state == "connected"


def test_a_step_the_controller_refuses_is_reported_and_nothing_more_is_sent(rig, controller, profile):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 5)
    feed.q = np.array(profile.arm.home) + 0.5  # 0.5 rad in 2 ms: far past the joint speed limit
    assert wait_until(lambda: out.status().state == "error")
    assert controller.fault == "joint speed limit exceeded"
    assert "refused servoJ" in out.status().last_error
    assert out.status().counts.get("servoj_refused") == 1
    refused = len(controller.calls_named("servoJ"))
    time.sleep(0.05)
    assert len(controller.calls_named("servoJ")) == refused


def test_open_driver_builds_it_from_the_profile(controller, profile, monkeypatch):
    monkeypatch.setattr(registry, "_cache", {})  # listed afresh, now that the stand-in is installed
    out = open_driver("output", f"ur-rtde://{HOST}", DriverContext(profile))
    assert isinstance(out, UrRtdeOutput)
    assert (out.frequency, out.lookahead, out.gain) == (500, 0.1, 300.0)
    assert UrRtdeOutput.unavailable() is None


@pytest.mark.parametrize("spec, message", [
    ("ur-rtde://h?frequency=1000", "frequency"),
    ("ur-rtde://h?lookahead=0.5", "lookahead"),
    ("ur-rtde://h?gain=50", "gain"),
])
def test_out_of_range_settings_are_refused_by_name(profile, spec, message):
    with pytest.raises(ValueError, match=message):
        UrRtdeOutput.create(UrRtdeOutput.parse_spec(spec), DriverContext(profile))


def test_unavailable_names_the_missing_modules_without_the_stand_in():
    if importlib.util.find_spec("rtde_control") is not None:
        pytest.skip("ur_rtde is installed here")
    reason = UrRtdeOutput.unavailable()
    assert "rtde_control" in reason and "rtde_receive" in reason
    assert "pip install 'telesim-gui[ur]'" in reason


# --- the controller's RTDE watchdog: the robot stops when this program does ------------------


def test_the_documented_watchdog_frequency_stops_the_robot_within_100_ms():
    assert ur_rtde_output.WATCHDOG_MIN_HZ == DOCUMENTED_WATCHDOG_HZ == 10.0  # 1 / 10 Hz = 100 ms


def test_connect_arms_the_watchdog_and_every_period_kicks_it(documented_watchdog, rig, controller):
    out, feed = rig()
    assert wait_until(lambda: len(controller.calls_named("kickWatchdog")) >= 50)  # idle: kicked too
    (armed,) = controller.calls_named("setWatchdog")
    assert armed.args == (DOCUMENTED_WATCHDOG_HZ,)
    assert armed.t <= controller.calls_named("kickWatchdog")[0].t
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 50)
    servo = controller.calls_named("servoJ")
    kicks = [c for c in controller.calls_named("kickWatchdog") if servo[0].t <= c.t <= servo[-1].t]
    assert len(kicks) >= len(servo) - 1  # one kick in every period that streamed
    assert not controller.watchdog_stops and out.status().state == "connected"


def test_a_driver_that_dies_leaves_the_robot_stopped_by_the_watchdog(documented_watchdog, rig, controller, monkeypatch):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 20)
    # The process dies: its servo thread ends without a word to the controller (no servoStop,
    # no stopScript), as a SIGKILL would end it; the pipeline goes on sending into the void.
    monkeypatch.setattr(out, "_shut", lambda *args: None)
    (servo,) = [t for t in threading.enumerate() if t.name == f"servoJ {out.name}"]
    out._stop.set()
    servo.join(3.0)
    assert not servo.is_alive()
    assert wait_until(lambda: controller.watchdog_stops, timeout=10.0)
    (stop,) = controller.watchdog_stops
    names = controller.names()
    said = names[max(i for i, n in enumerate(names) if n in ("servoJ", "kickWatchdog")) + 1:]
    assert "servoStop" not in said and "stopScript" not in said and "watchdog stop" in said
    last_word = max(c.t for c in controller.calls if c.name in ("servoJ", "kickWatchdog"))
    assert stop.last_input >= last_word  # stopped for the silence after the driver's last call…
    assert stop.at - stop.last_input == pytest.approx(1.0 / DOCUMENTED_WATCHDOG_HZ)  # …within 100 ms
    assert not controller.program_running
    np.testing.assert_allclose(controller.q_target, stop.q)  # held where it was, not servoing on
    assert controller.servo_j(np.array(stop.q) + 0.001, 0.002) is False  # and refuses to move


def test_a_frozen_driver_is_stopped_and_streams_again_only_once_connected_afresh(documented_watchdog, rig, controller):
    out, feed = rig()
    feed.engaged = True
    assert wait_until(lambda: servo_count(controller) >= 10)
    controller.pause_client()  # the process is frozen inside its servo loop
    try:
        assert wait_until(lambda: controller.watchdog_stops, timeout=10.0)
    finally:
        controller.resume_client()
    stopped_at = controller.calls_named("watchdog stop")[0].t
    assert wait_until(lambda: out.status().state == "error")
    status = out.status()
    assert "watchdog" in status.last_error and HOST in status.last_error
    assert status.counts.get("watchdog_kicks_refused") == 1
    time.sleep(0.05)  # 25 periods in which nothing may be streamed
    assert not [c for c in controller.calls_named("servoJ") if c.t > stopped_at]
    out.close()
    out.connect()  # a fresh connection uploads the script, arms the watchdog again, and waits for an engage
    assert wait_until(lambda: out.status().state == "connected")
    assert len(controller.calls_named("setWatchdog")) == 2
    feed.engaged = False
    time.sleep(0.02)
    feed.engaged = True
    assert wait_until(lambda: [c for c in controller.calls_named("servoJ") if c.t > stopped_at])


def test_a_controller_that_cannot_arm_the_watchdog_is_never_streamed_to(controller, profile):
    controller.watchdog_supported = False
    out = UrRtdeOutput(HOST)
    out.connect()
    assert wait_until(lambda: out.status().state == "error")
    assert "watchdog" in out.status().last_error and HOST in out.status().last_error
    out.send(JointCommand(0.0, np.array(profile.arm.home), True, GripperCommand(0.0, 100.0)))
    time.sleep(0.05)
    assert not controller.calls_named("servoJ")
    out.close()
    assert "stopScript" in controller.names()  # and the script it started is stopped again
