"""An opening the safety filter refuses holds the gripper, not the arm (safety_filter.py): pushed
down onto the table with the T42 closed, an operator who opens the hand and lifts it gets the
arm off the table, the fingers opening once they are clear. Held together, every step upwards
was refused for the fingers' opening and the arm stood engaged and still for good."""

from __future__ import annotations

from telesim_gui.core.bench.audit import CommandAudit
from tests.motion.conftest import Driver, sample

DOWN_M_S = 0.05


def test_an_unsafe_opening_holds_the_gripper_and_lets_the_arm_lift_off_the_table(fresh, ur3):
    tcp0, q0 = fresh.kin.tcp_pose(fresh.q)
    table = ur3.profile.task.table.top_z
    phase = {"down_until": None}

    def hand(t):
        if phase["down_until"] is None:  # closed, down towards the table until the filter holds it
            return sample(t, tcp0 - [0.0, 0.0, DOWN_M_S * t], q0, grip=1.0)
        # then opened, and up again from where the hand had gone
        low = tcp0 - [0.0, 0.0, DOWN_M_S * phase["down_until"]]
        return sample(t, low + [0.0, 0.0, DOWN_M_S * (t - phase["down_until"])], q0, grip=0.0)

    drive = Driver(fresh, hand)
    for _ in range(400):  # at most 8 s down
        drive.run(0.02)
        if "would touch the table" in drive.commands[-1].hold_reason:
            break
    assert "would touch the table" in drive.commands[-1].hold_reason, "the filter never held the descent"
    held_z = fresh.kin.tcp_pose(fresh.q)[0][2]
    closed = drive.commands[-1].gripper.position
    drive.run(0.5)  # the hand stays low a moment: the arm is held there, engaged
    phase["down_until"] = drive.t
    n = len(drive.commands)
    drive.run(4.0)
    after = drive.commands[n:]
    assert fresh.kin.tcp_pose(fresh.q)[0][2] > held_z + 0.1  # the arm left the table
    held = [c for c in after if c.hold_reason.startswith("gripper held")]
    assert held, "opening at the table was never refused: the scene does not test the rule"
    assert all(c.gripper.position == closed for c in held)  # refused: kept where it was
    assert after[-1].gripper.position < closed and after[-1].hold_reason == ""  # and opened once clear
    assert all(c.engaged for c in drive.commands)
    audit = CommandAudit(ur3, 1.0 / fresh.dt, self_every=1)
    try:
        report = audit.audit(drive.commands)
    finally:
        audit.close()
    assert report.violations == 0, report.examples
    assert table < held_z
