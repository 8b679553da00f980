"""The T42 driver against a pty stand-in for its Arduino (telesim_gui/testing/arduino_t42.py): the
100 Hz command stream with offsets, readings back, the host-side force limit, garbage, unplug
and replug, the E-stop, and choosing the port."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.registry import open_driver
from telesim_gui.core.devices.t42.gripper import T42Gripper
from telesim_gui.core.devices.t42.protocol import PwmReading
from telesim_gui.core.messages.command import GripperCommand
from telesim_gui.testing.arduino_t42 import ArduinoT42, ticks

CONTACT = 75.0  # the stand-in's cube, motor degrees: right (offset 10) meets it at 65, left (20) at 55


@pytest.fixture(scope="module")
def context():
    return DriverContext(profile=load_profile("ur3_t42", deep=False).profile)


@pytest.fixture
def arduino(tmp_path):
    board = ArduinoT42(tmp_path, contact_deg=CONTACT).plug()
    yield board
    board.unplug()


@pytest.fixture
def gripper(arduino, context):
    g = open_driver("gripper", f"t42:{arduino.path}", context)
    g.connect()
    yield g
    g.close()


def drive(gripper, command, until, timeout=5.0) -> bool:
    """Send `command` as the pipeline would (every few ms) until `until()` holds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        gripper.send(command, time.monotonic())
        if until():
            return True
        time.sleep(0.004)
    return until()


def near(value, target, tol=0.5) -> bool:
    return value is not None and abs(value - target) <= tol


def test_the_latest_command_is_streamed_at_100hz_with_offsets(gripper, arduino):
    assert gripper.offsets == {"left": 20.0, "right": 10.0}  # from the profile
    gripper.send(GripperCommand(50.0, 30.0), 0.0)  # once: the driver keeps resending it
    deadline = time.monotonic() + 5.0
    while not arduino.commands() and time.monotonic() < deadline:
        time.sleep(0.01)
    start = len(arduino.commands())
    deadline = time.monotonic() + 5.0
    while len(arduino.commands()) < start + 40 and time.monotonic() < deadline:
        time.sleep(0.01)
    commands = arduino.commands()[start:]
    assert len(commands) >= 40
    assert {(r, left) for _, r, left in commands} == {(ticks(60.0), ticks(70.0))}  # 50 + offsets
    assert arduino.lines()[-1] == b"Right:1365,Left:1592"
    gaps = sorted(b[0] - a[0] for a, b in zip(commands, commands[1:], strict=False))
    assert 0.005 < gaps[len(gaps) // 2] < 0.02  # median interval: ~10 ms, the original host's


def test_position_and_load_are_read_back_per_finger(gripper, arduino):
    assert gripper.position_and_load() == (None, None)  # nothing heard yet
    # Until each finger is there: the fingers move at the servos' speed, and the mean of the two
    # can be within tolerance while one of them is still a step short (seen once in CI).
    assert drive(gripper, GripperCommand(40.0, 30.0),
                 lambda: all(near(f.position, 40.0) for f in gripper.fingers().values()))
    assert near(gripper.position_and_load()[0], 40.0)
    assert gripper.position_and_load()[1] == 0.0  # open air: no load
    fingers = gripper.fingers()
    assert near(fingers["right"].position, 40.0) and near(fingers["left"].position, 40.0)
    assert near(arduino.finger("right"), 50.0) and near(arduino.finger("left"), 60.0)
    assert drive(gripper, GripperCommand(40.0, 30.0), lambda: gripper.pwm() is not None)
    assert gripper.pwm() == PwmReading(885, 0)
    status = gripper.status()
    assert status.state == "connected" and near(status.position, 40.0)


def test_the_force_limit_stops_each_finger_at_the_cube_and_opening_releases_it(gripper, arduino):
    # At 60 the left finger (offset 20) is 5° into the cube, the right one (offset 10) not yet.
    assert drive(gripper, GripperCommand(60.0, 30.0), lambda: gripper.fingers()["left"].limited)
    assert drive(gripper, GripperCommand(60.0, 30.0), lambda: near(arduino.finger("right"), 70.0))
    assert not gripper.fingers()["right"].limited
    left_at = arduino.finger("left")
    assert CONTACT < left_at < CONTACT + 6  # stopped at contact+, short of its goal (80)
    # Fully closed: the right finger stops at the cube too; the left stays held.
    assert drive(gripper, GripperCommand(115.0, 30.0), lambda: gripper.fingers()["right"].limited)
    drive(gripper, GripperCommand(115.0, 30.0), lambda: False, timeout=0.3)
    assert CONTACT < arduino.finger("right") < CONTACT + 6  # goal would be 125
    assert near(arduino.finger("left"), left_at, 1.0)
    assert arduino.commands()[-1][1:] == (ticks(gripper.fingers()["right"].held_at + 10.0),
                                          ticks(gripper.fingers()["left"].held_at + 20.0))
    assert gripper.status().counts["force_limited"] == 2
    # Opening below the held position lets go of both; the fingers follow the command again.
    assert drive(gripper, GripperCommand(20.0, 30.0),
                 lambda: near(arduino.finger("right"), 30.0) and near(arduino.finger("left"), 40.0))
    assert not any(f.limited for f in gripper.fingers().values())


def test_a_finger_that_passes_the_limit_between_two_load_lines_is_held_at_its_goal(tmp_path, context):
    # 25 reports a second at 150 °/s: 6° a step, so the left finger goes from below the limit
    # (contact + 3°) to its goal (contact + 5°) between two lines, as a loaded host sees it.
    board = ArduinoT42(tmp_path, contact_deg=CONTACT, report_hz=25.0).plug()
    g = open_driver("gripper", f"t42:{board.path}", context)
    g.connect()
    try:
        assert drive(g, GripperCommand(60.0, 30.0), lambda: g.fingers()["left"].limited)
        held = g.fingers()["left"].held_at
        # Closing further keeps it where it was held: the squeeze does not grow.
        drive(g, GripperCommand(115.0, 30.0), lambda: False, timeout=0.5)
        assert near(board.finger("left"), held + 20.0, 1.0)
    finally:
        g.close()
        board.unplug()


def test_without_a_tight_limit_the_fingers_squeeze_through(gripper, arduino):
    # The stand-in's load tops out at 100 %: a 100 % limit never trips, so the limit above is
    # what stopped the fingers, not the stand-in.
    assert drive(gripper, GripperCommand(115.0, 100.0),
                 lambda: near(arduino.finger("right"), 125.0) and near(arduino.finger("left"), 135.0))
    assert near(gripper.position_and_load()[1], 100.0)
    assert "force_limited" not in gripper.status().counts


def test_garbage_and_boot_text_are_counted_and_ignored(gripper, arduino):
    assert drive(gripper, GripperCommand(30.0, 30.0), lambda: near(gripper.position_and_load()[0], 30.0))
    boot = gripper.status().counts.get("garbage", 0)
    assert boot >= 2  # the stand-in's boot banner
    arduino.inject(b"\x00\xff\xfe noise\r\nPose/Right:12\nLoad/Right:a,Left:b\n")
    assert drive(gripper, GripperCommand(30.0, 30.0), lambda: gripper.status().counts["garbage"] >= boot + 3)
    arduino.inject(b"Pose/Right:9999,Left:9999\n")  # well-formed lines still count as readings
    drive(gripper, GripperCommand(30.0, 30.0), lambda: False, timeout=0.2)
    assert gripper.status().counts["garbage"] == boot + 3
    assert near(gripper.position_and_load()[0], 30.0)
    assert gripper.status().state == "connected"


def test_unplugged_it_shows_an_error_keeps_taking_commands_and_comes_back(gripper, arduino):
    assert drive(gripper, GripperCommand(30.0, 30.0), lambda: near(gripper.position_and_load()[0], 30.0))
    arduino.unplug()
    assert drive(gripper, GripperCommand(30.0, 30.0), lambda: gripper.status().state == "error")
    status = gripper.status()
    assert status.last_error.startswith(f"T42 on {arduino.path}: unplugged — reconnecting")
    assert (status.position, status.load_pct) == (None, None)
    drive(gripper, GripperCommand(35.0, 30.0), lambda: False, timeout=0.2)  # send() while gone
    arduino.plug()
    plugged = len(arduino.commands())
    assert drive(gripper, GripperCommand(35.0, 30.0), lambda: len(arduino.commands()) > plugged + 5)
    assert gripper.status().state == "connected"
    assert gripper.status().counts["reconnects"] == 1
    assert arduino.commands()[-1][1:] == (ticks(45.0), ticks(55.0))
    assert drive(gripper, GripperCommand(35.0, 30.0), lambda: near(gripper.position_and_load()[0], 35.0))


def test_the_e_stop_holds_where_the_fingers_are_and_sends_nothing_more(gripper, arduino):
    assert drive(gripper, GripperCommand(0.0, 30.0), lambda: near(gripper.position_and_load()[0], 0.0))
    assert drive(gripper, GripperCommand(115.0, 100.0), lambda: arduino.finger("right") > 40.0)
    gripper.stop()
    assert gripper.status().state == "stopped"
    drive(gripper, GripperCommand(115.0, 100.0), lambda: False, timeout=0.1)
    held = len(arduino.commands())
    drive(gripper, GripperCommand(115.0, 100.0), lambda: False, timeout=0.3)
    assert len(arduino.commands()) == held  # silence after the hold
    _, right, left = arduino.commands()[-1]
    assert ticks(40.0) < right < ticks(100.0) and left < ticks(110.0)  # a hold, not the goal
    assert arduino.finger("right") < 100.0  # it stopped well short of 125
    gripper.resume()
    assert drive(gripper, GripperCommand(10.0, 30.0), lambda: near(arduino.finger("right"), 20.0))


def test_offsets_change_live(gripper, arduino):
    assert drive(gripper, GripperCommand(50.0, 30.0), lambda: near(gripper.position_and_load()[0], 50.0))
    gripper.set_offsets(left=25.0, right=5.0)
    assert drive(gripper, GripperCommand(50.0, 30.0),
                 lambda: arduino.commands()[-1][1:] == (ticks(55.0), ticks(75.0)))
    assert drive(gripper, GripperCommand(50.0, 30.0),
                 lambda: near(arduino.finger("left"), 75.0) and near(arduino.finger("right"), 55.0))
    # Read back in the new offsets, finger by finger (the old ones would give 45 and 55: their
    # mean is 50 either way). Waited for: a reading comes up to 10 ms after the move.
    assert drive(gripper, GripperCommand(50.0, 30.0),
                 lambda: all(near(f.position, 50.0) for f in gripper.fingers().values()))
    with pytest.raises(ValueError, match="left offset"):
        gripper.set_offsets(left=float("nan"))


def test_auto_finds_the_board_by_usb_id_and_rescans_after_a_replug(monkeypatch, tmp_path, context):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first, second = ArduinoT42(tmp_path / "a").plug(), ArduinoT42(tmp_path / "b")
    ports = [SimpleNamespace(device="/dev/ttyS0", vid=None, pid=None),
             SimpleNamespace(device=str(first.path), vid=0x2341, pid=0x0043)]
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: list(ports))
    g = open_driver("gripper", "t42:auto", context)
    try:
        g.connect()
        assert drive(g, GripperCommand(30.0, 30.0), lambda: len(first.commands()) > 3)
        # The board comes back under another name, as after a replug into another socket.
        first.unplug()
        second.plug()
        ports[1] = SimpleNamespace(device=str(second.path), vid=0x1A86, pid=0x7523)
        assert drive(g, GripperCommand(30.0, 30.0), lambda: len(second.commands()) > 3)
        assert g.status().state == "connected"
    finally:
        g.close()
        first.unplug()
        second.unplug()


def test_a_bad_spec_or_a_missing_port_gives_one_clear_message(monkeypatch, tmp_path, context):
    with pytest.raises(ValueError, match="vid: 'zz' is not a hexadecimal USB id"):
        open_driver("gripper", "t42:auto?vid=zz", context)
    with pytest.raises(ValueError, match="unknown option 'speed'"):
        open_driver("gripper", "t42:auto?speed=3", context)
    with pytest.raises(ValueError, match="baud: 'fast' is not a whole number"):
        open_driver("gripper", "t42:/dev/ttyACM0?baud=fast", context)
    missing = open_driver("gripper", f"t42:{tmp_path}/ttyACM9", context)
    with pytest.raises(ConnectionError, match=f"T42 on {tmp_path}/ttyACM9: cannot open the port"):
        missing.connect()
    assert missing.status().state == "error"
    assert missing.status().last_error.startswith(f"T42 on {tmp_path}/ttyACM9")
    missing.close()
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: [])
    with pytest.raises(ConnectionError, match="no T42 gripper found"):
        open_driver("gripper", "t42:auto", context).connect()


def test_send_and_status_never_raise_and_close_is_safe_twice(gripper, arduino):
    gripper.send(GripperCommand(float("nan"), 30.0), 0.0)
    assert gripper.status().counts["bad_command"] == 1
    assert drive(gripper, GripperCommand(20.0, 30.0), lambda: len(arduino.commands()) > 3)
    assert all(c[1] != 0 for c in arduino.commands())  # the NaN never reached the wire
    thread = gripper._thread
    gripper.close()
    gripper.close()
    assert not thread.is_alive()
    assert gripper.status().state == "disconnected"
    gripper.send(GripperCommand(20.0, 30.0), 0.0)  # after close: ignored
    assert gripper.status().position is None


def test_the_class_is_the_registered_t42_driver(context):
    g = open_driver("gripper", "t42:COM3?baud=57600", context)
    assert isinstance(g, T42Gripper) and (g.port, g.baud) == ("COM3", 57600)
    assert T42Gripper.unavailable() is None
    assert T42Gripper.format_spec(g.parameters()) == "t42:COM3?baud=57600"
