"""The T42 as the session's gripper: chosen by spec, fed by the pipeline, and the finger offsets
the experimenter calibrates in the Gripper panel reach the firmware at once."""

from __future__ import annotations

import time

import pytest

from telesim_gui.testing.arduino_t42 import ArduinoT42, ticks


@pytest.fixture
def arduino(tmp_path):
    board = ArduinoT42(tmp_path).plug()
    yield board
    board.unplug()


def _wait(predicate, timeout=10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def test_calibrated_offsets_reach_the_gripper_and_the_estop_stops_it(controller, arduino):
    c = controller
    c.use_gripper(f"t42:{arduino.path}")
    assert _wait(lambda: c.gripper_spec == f"t42:{arduino.path}")
    assert _wait(lambda: c.gripper_output.status().state == "connected")
    # The virtual controller's gripper is open: 0° a finger, plus the profile's offsets.
    assert _wait(lambda: arduino.commands() and arduino.commands()[-1][1:] == (ticks(10.0), ticks(20.0)))
    assert c.limits.set_finger_offset("left", 27.5)  # as the panel's spin box does
    assert _wait(lambda: arduino.commands()[-1][1:] == (ticks(10.0), ticks(27.5)))
    assert c.gripper_output.offsets == {"left": 27.5, "right": 10.0}
    c.trip_estop()
    assert _wait(lambda: c.gripper_output.status().state == "stopped")
    # What was on the wire when the E-stop tripped still arrives (under load the board's reader
    # lags the driver's writes by a line or two), and the one hold line follows; then the stream
    # ends. A driver still streaming at 100 Hz never goes quiet.
    assert _quiet(arduino), "the driver kept commanding the gripper after the E-stop"
    settled = len(arduino.commands())
    time.sleep(0.3)
    assert len(arduino.commands()) == settled


def _quiet(board, gap=0.15, timeout=5.0) -> bool:
    """True once no command has arrived for ``gap`` seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        seen = len(board.commands())
        time.sleep(gap)
        if len(board.commands()) == seen:
            return True
    return False
