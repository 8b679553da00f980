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
    count = len(arduino.commands())
    time.sleep(0.2)
    assert len(arduino.commands()) <= count + 1  # at most the one hold line, then silence
