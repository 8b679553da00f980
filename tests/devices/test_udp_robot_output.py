"""The udp-robot output against the stand-in controller and raw sockets, all on loopback: commands
arrive in order, joint states come back, the stop goes out at once and nothing follows it, and
whatever the robot side sends is counted, never fatal."""

from __future__ import annotations

import json
import socket
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.udp import udp_robot_output
from telesim_gui.core.devices.udp.udp_robot_output import JOINT_DROPS, UdpRobotOutput, parse_joints
from telesim_gui.core.devices.udp.udp_robot_standin import UdpRobotStandIn
from telesim_gui.core.messages.command import GripperCommand, JointCommand

HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
GRIP = GripperCommand(0.0, 50.0)


def command(q, engaged=True, t=0.0) -> JointCommand:
    return JointCommand(t, np.array(q, dtype=float), engaged, GRIP)


def wait_until(predicate, timeout=5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return predicate()


@pytest.fixture
def robot():
    with UdpRobotStandIn(HOME) as standin:
        yield standin


@pytest.fixture
def output(robot):
    host, port = robot.address
    out = UdpRobotOutput(host, port, n_joints=6)
    out.connect()
    yield out
    out.close()


def test_the_registry_builds_it_from_a_spec_with_the_profiles_joints(robot):
    context = DriverContext(load_profile("ur3_t42", deep=False).profile)
    host, port = robot.address
    out = registry.open_driver("output", f"udp-robot://{host}:{port}", context)
    assert isinstance(out, UdpRobotOutput) and not out.simulated and out.n_joints == 6
    assert UdpRobotOutput.format_spec(UdpRobotOutput.parse_spec(f"udp-robot://{host}:{port}")) == \
        f"udp-robot://{host}:{port}"
    with pytest.raises(ValueError, match="give the robot's address"):
        registry.open_driver("output", "udp-robot:", context)
    with pytest.raises(ValueError, match="port: 'x' is not a whole number|Port could not be cast"):
        registry.open_driver("output", "udp-robot://127.0.0.1:x", context)


def test_joint_states_come_back_and_commands_arrive_in_order(robot, output):
    assert wait_until(lambda: output.reported_joints() is not None), "no joint states came back"
    np.testing.assert_allclose(output.reported_joints(), HOME)
    target = np.array(HOME) + 0.2
    for k in range(50):
        output.send(command(target, engaged=True, t=k * 0.002))
    assert robot.wait_for(lambda: len(robot._commands) == 50, 5.0)
    arrivals = robot.commands()
    assert [a.seq for a in arrivals] == list(range(1, 51))
    assert all(a.engaged and a.t_sent <= a.arrived for a in arrivals)
    assert output.status().sent == 50 and output.status().state == "connected"
    # The stand-in follows with a lag, and says so: the output reports where it went.
    assert wait_until(lambda: np.allclose(output.reported_joints(), target, atol=1e-3))


def test_a_stop_goes_out_at_once_and_no_command_follows_it(robot, output):
    assert wait_until(lambda: output.reported_joints() is not None)
    output.send(command(HOME, engaged=True))
    assert robot.wait_for(lambda: len(robot._commands) == 1, 5.0)
    tripped = time.monotonic()
    output.stop()
    stop = robot.first_stop_after(tripped, 5.0)
    assert stop is not None and stop.t_sent >= tripped and robot.holding
    assert output.status().state == "stopped" and output.status().counts["stops_sent"] >= 1
    output.send(command(np.array(HOME) + 0.3, engaged=True))
    time.sleep(0.05)
    assert robot.commands_sent_after(tripped) == 0
    # Resumed, an engaged command is still held back: first the operator lets go.
    output.resume()
    output.send(command(np.array(HOME) + 0.3, engaged=True))
    output.send(command(HOME, engaged=False))
    output.send(command(HOME, engaged=True))
    assert robot.wait_for(lambda: robot.commands_sent_after(tripped) == 2, 5.0)
    assert [a.engaged for a in robot.commands()[-2:]] == [False, True]
    assert output.status().counts["held_until_disengaged"] == 1 and not robot.holding


def test_close_leaves_the_robot_stopped(robot, output):
    output.send(command(HOME))
    assert robot.wait_for(lambda: len(robot._commands) == 1, 5.0)
    closing = time.monotonic()
    output.close()
    assert robot.first_stop_after(closing, 5.0) is not None
    assert output.status().state == "disconnected" and output.reported_joints() is None


GARBAGE = {
    b"\xff\xfe": "not_utf8",
    b"{nope": "not_json",
    b"[1, 2]": "not_object",
    b'{"type": "status"}': "unknown_type",
    b'{"type": "joints", "t": 1.0}': "missing_field",
    b'{"type": "joints", "t": "now", "q": [0, 0, 0, 0, 0, 0]}': "wrong_type",
    b'{"type": "joints", "t": 1.0, "q": [0, 0, true, 0, 0, 0]}': "wrong_type",
    b'{"type": "joints", "t": 1.0, "q": [0, 0, 0]}': "wrong_length",
    b'{"type": "joints", "t": 1.0, "q": [0, 0, 0, 0, 0, NaN]}': "not_json",
    b'{"type": "joints", "t": 1.0, "q": [0, 0, 0, 0, 0, 1e999]}': "non_finite",
    b'{"type": "joints", "t": 1.0, "q": [0, 0, 0, 0, 0, ' + b"9" * 400 + b"]}": "non_finite",
    b" " * 5000: "too_large",
}


@pytest.mark.parametrize(("data", "reason"), GARBAGE.items())
def test_each_kind_of_garbage_has_its_reason(data, reason):
    assert parse_joints(data, 6) == reason and reason in JOINT_DROPS


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=300) | st.text(max_size=200).map(str.encode))
def test_parsing_never_raises(data):
    result = parse_joints(data, 6)
    assert isinstance(result, str) or (isinstance(result, tuple) and result[1].shape == (6,))


def test_garbage_from_the_robot_is_counted_and_the_link_lives_on():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as fake_robot:
        fake_robot.bind(("127.0.0.1", 0))
        fake_robot.settimeout(5.0)
        out = UdpRobotOutput(*fake_robot.getsockname(), n_joints=6)
        out.connect()
        try:
            hello, peer = fake_robot.recvfrom(4096)  # it says where it is before anything else
            assert json.loads(hello)["type"] == "hello"
            for data in GARBAGE:
                fake_robot.sendto(data, peer)

            def joints(t, q):
                return json.dumps({"type": "joints", "t": t, "q": q}).encode()

            fake_robot.sendto(joints(10.0, HOME), peer)
            fake_robot.sendto(joints(9.0, [1.0] * 6), peer)  # older than the last: reordered
            assert wait_until(lambda: sum(out.status().counts.values()) >= len(GARBAGE) + 1)
            counts = out.status().counts
            for reason in set(GARBAGE.values()) | {"out_of_order"}:
                assert counts[reason] >= 1, reason
            np.testing.assert_allclose(out.reported_joints(), HOME)
            assert out.status().state == "connected"
            out.send(command(HOME))
            sent = json.loads(fake_robot.recv(4096))
            while sent["type"] != "command":  # hellos may still be on their way
                sent = json.loads(fake_robot.recv(4096))
            assert sent["seq"] == 1 and sent["q"] == HOME and sent["engaged"] is True
        finally:
            out.close()


def test_datagrams_from_anyone_but_the_robot_are_not_taken(robot, output):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stranger:
        assert wait_until(lambda: output.reported_joints() is not None)
        port = output.local_address[1]
        for _ in range(20):
            stranger.sendto(json.dumps({"type": "joints", "t": 1e9, "q": [3.0] * 6}).encode(), ("127.0.0.1", port))
        time.sleep(0.1)
        np.testing.assert_allclose(output.reported_joints(), HOME, atol=1e-6)


def test_with_nobody_listening_send_counts_errors_and_never_blocks():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed at once: nothing listens there
    out = UdpRobotOutput("127.0.0.1", port, n_joints=6)
    out.connect()
    try:
        for _ in range(200):
            out.send(command(HOME))
        assert wait_until(lambda: out.status().counts["send_errors"] >= 1)
        assert out.status().state == "connected" and out.reported_joints() is None
    finally:
        out.close()


def test_the_standin_holds_on_stop_until_a_disengaged_command():
    with UdpRobotStandIn(HOME, time_constant_s=2.0) as robot:  # slow, so the stop lands mid-way
        out = UdpRobotOutput(*robot.address, n_joints=6)
        out.connect()
        try:
            away = np.array(HOME) + 0.5
            out.send(command(away))
            assert wait_until(lambda: robot.q[0] > 0.01)
            out.stop()
            assert robot.wait_for(lambda: robot.holding, 5.0)
            held = robot.q
            time.sleep(0.1)
            np.testing.assert_allclose(robot.q, held, atol=1e-9)
            assert np.max(np.abs(held - away)) > 0.1  # it stopped short of the target
            out.resume()
            out.send(command(away, engaged=False))  # re-armed: it follows again
            assert wait_until(lambda: robot.q[0] > held[0] + 0.01)
        finally:
            out.close()


def test_a_stop_pressed_while_a_command_is_being_sent_goes_out_after_it(robot, output, monkeypatch):
    """The E-stop's thread calls stop() while the pipeline's thread is inside send(): the
    command that was already on its way goes first, the stop after it, nothing after that."""
    inside_send, stop_called = threading.Event(), threading.Event()

    class SlowClock:  # the sender, stamping t_sent, is held there until stop() has been called
        @staticmethod
        def monotonic():
            if threading.current_thread().name == "pipeline" and not inside_send.is_set():
                inside_send.set()
                stop_called.wait(5.0)  # with the wire held, stop() cannot go before this ends
            return time.monotonic()

    monkeypatch.setattr(udp_robot_output, "time", SlowClock)
    sender = threading.Thread(target=output.send, args=(command(HOME),), name="pipeline")
    sender.start()
    assert inside_send.wait(5.0)
    stopper = threading.Thread(target=output.stop, name="estop")
    stopper.start()
    stopper.join(0.3)  # returns at once if stop() did not wait for the command on its way
    stop_called.set()
    sender.join(5.0)
    stopper.join(5.0)
    monkeypatch.undo()
    output.send(command(HOME))  # stopped: nothing goes
    stop = robot.first_stop_after(0.0, 5.0)
    assert stop is not None and robot.wait_for(lambda: len(robot._commands) == 1, 5.0)
    time.sleep(0.05)
    assert robot.commands()[0].t_sent < stop.t_sent
    assert robot.commands_sent_after(stop.t_sent) == 0 and len(robot.commands()) == 1


def test_joint_states_age_from_their_arrival_not_from_being_read(robot, output):
    assert wait_until(lambda: output.reported_state() is not None)
    q, measured = output.reported_state()
    assert time.monotonic() - measured < 0.1
    robot.close()  # the robot goes quiet
    time.sleep(0.3)
    state = output.reported_state()
    assert state is None or time.monotonic() - state[1] >= 0.3  # still the old measurement's time
