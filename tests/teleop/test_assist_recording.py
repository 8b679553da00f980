"""What a window's recording holds (a LiveRecording in the controller, as the window's Record
button and study phases make them): /assist/state once in direct, and the outputs' reported
state at a steady rate even while the arm stands still (it used to hold one /robot/state and one
/gripper/state value for a whole recording of a still arm)."""

from __future__ import annotations

import time
from collections import Counter

from telesim_gui.core.recording.channels import ASSIST_STATE, COMMAND, GRIPPER_STATE, ROBOT_STATE
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.taps import KEEP_EVERY
from telesim_gui.testing.conformance.waiting import wait_until


def test_a_still_arm_is_recorded_still_and_direct_once(controller, tmp_path):
    c = controller
    path = tmp_path / "still.mcap"
    c.start_recording(str(path))
    assert wait_until(lambda: c.recording_status().received > 6 * KEEP_EVERY * 3, 30.0)  # ≥ 6 × 25 cycles
    time.sleep(0.2)
    assert "0 dropped" in c.stop_recording()
    records = list(Recording(path))
    topics = Counter(r.topic for r in records)
    cycles = topics[COMMAND]
    assert cycles >= 6 * KEEP_EVERY
    # Never engaged: the joints and the gripper never changed, and are there all along.
    assert topics[ROBOT_STATE] >= cycles // KEEP_EVERY - 1 and topics[GRIPPER_STATE] >= cycles // KEEP_EVERY - 1
    robot_t = [r.value.t for r in records if r.topic == ROBOT_STATE]
    command_t = [r.value.t for r in records if r.topic == COMMAND]
    assert robot_t[0] == command_t[0] and sum(t > robot_t[-1] for t in command_t) < KEEP_EVERY
    # Direct all along: said once, at the start.
    states = [r.value for r in records if r.topic == ASSIST_STATE]
    assert [(s.mode, s.active) for s in states] == [("direct", False)] and states[0].t == command_t[0]
