"""The clutch never moves the arm on engage; the watchdog holds after 100 ms without a valid
sample and only a fresh engage resumes; E-stop latches."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.motion.clutch import ClutchState
from telesim_gui.core.twin.transforms import quat_about_z

from .conftest import Driver, sample

FAR = np.array([1.3, -0.7, 0.9])  # wherever the hand happens to be: nowhere near the TCP
TURNED = quat_about_z(np.radians(40))


def test_engaging_never_moves_the_arm(fresh):
    home = fresh.q.copy()
    d = Driver(fresh, lambda t: sample(t, FAR, TURNED, engage=t >= 0.2))
    cmds = d.run(0.6)
    engaged = [c for c in cmds if c.engaged]
    assert len(engaged) > 150
    assert max(np.max(np.abs(c.q - home)) for c in cmds) < 1e-9
    assert all(c.hold_reason == "" for c in engaged)  # tracking, not held: the target is the TCP


def test_the_arm_follows_the_hand_relative_to_engage(fresh):
    tcp0, _ = fresh.kin.tcp_pose(fresh.q)
    move = np.array([0.0, 0.02, -0.01])

    def hand(t):
        return sample(t, FAR + (move if t >= 0.5 else 0.0), TURNED, engage=t >= 0.2)

    Driver(fresh, hand).run(1.5)
    tcp, _ = fresh.kin.tcp_pose(fresh.q)
    assert np.linalg.norm(tcp - (tcp0 + move)) < 1e-3


def test_clutch_binds_on_edges_only():
    c = ClutchState()
    c.update(True, [0, 0, 0], [0, 0, 0, 1], [1, 1, 1], [0, 0, 0, 1])
    assert c.engaged
    c.release("watchdog")
    c.update(True, [5, 5, 5], [0, 0, 0, 1], [1, 1, 1], [0, 0, 0, 1])  # button still held
    assert not c.engaged and c.released_by == "watchdog"
    c.update(False, [5, 5, 5], [0, 0, 0, 1], [1, 1, 1], [0, 0, 0, 1])
    c.update(True, [5, 5, 5], [0, 0, 0, 1], [2, 2, 2], [0, 0, 0, 1])
    p, _ = c.target([5.1, 5, 5], [0, 0, 0, 1])
    assert np.allclose(p, [2.1, 2, 2])


def test_watchdog_holds_after_100_ms_and_needs_a_fresh_engage(fresh):
    tcp0, _ = fresh.kin.tcp_pose(fresh.q)

    def hand(t):
        offset = np.array([0.1 * np.sin(2 * (t - 0.3)), 0.0, 0.0]) if t > 0.3 else np.zeros(3)
        valid = not 1.0 <= t < 1.6  # tracking lost for 0.6 s
        engage = t >= 0.2 and not 2.0 <= t < 2.2  # the user re-engages at 2.2 s
        return sample(t, tcp0 + offset, engage=engage, valid=valid)

    d = Driver(fresh, hand)
    cmds = d.run(3.0)
    by_t = {round(c.t, 3): c for c in cmds}
    # Last valid sample at 1.0 - 1/90; the clutch lets go within 100 ms plus a cycle of that.
    released = min(c.t for c in cmds if c.t > 1.0 and "no valid sample" in c.hold_reason)
    assert 1.0 + 0.1 - 1 / 90 - 1e-9 <= released <= 1.0 + 0.1 + 0.003
    # It decelerates to a hold: joint speed falls and ends at zero, within the caps throughout.
    after = [c for c in cmds if released <= c.t < 1.9]
    speeds = [np.linalg.norm(b.q - a.q) / fresh.dt for a, b in zip(after, after[1:], strict=False)]
    assert speeds[-1] < 1e-9 and all(s2 <= s1 + 1e-9 for s1, s2 in zip(speeds, speeds[1:], strict=False))
    # Tracking came back at 1.6 s but the arm stays held until the fresh engage at 2.2 s.
    assert all(c.hold_reason for c in cmds if 1.6 < c.t < 2.2)
    assert by_t[2.6].hold_reason == "" and by_t[2.6].engaged
    assert fresh.counters.watchdog_trips == 1


def test_estop_latches_until_reset(fresh):
    tcp0, _ = fresh.kin.tcp_pose(fresh.q)
    d = Driver(fresh, lambda t: sample(t, tcp0 + [0.05 * np.sin(3 * t), 0, 0], engage=t >= 0.2))
    d.run(0.8)
    fresh.estop()
    held = d.run(0.5)[-250:]
    assert all(c.hold_reason == "E-stop" and not c.engaged for c in held)
    assert np.allclose(held[-1].q, held[-2].q)  # stopped (after braking within the caps)
    fresh.reset_estop()
    d.run(0.3)
    assert d.commands[-1].hold_reason != ""  # E-stop also released the clutch: engage again
