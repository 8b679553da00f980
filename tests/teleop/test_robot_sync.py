"""A real robot and its twin: nothing is sent before the robot says where it is, the twin starts
from there, and the arm holds when the robot stops following (robot_sync.py)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from telesim_gui.core.devices import registry
from telesim_gui.core.devices.robot_output import RobotOutput
from telesim_gui.core.rig.robot_sync import RobotSync

NAMES = ["a", "b", "c"]


# --- the rules, on their own ---------------------------------------------------------------------
def test_nothing_is_sent_until_the_robot_has_been_seen_still():
    sync = RobotSync(NAMES, divergence_rad=0.2, divergence_s=0.3)
    here = np.array([0.1, -0.5, 1.0])
    v = sync.check(np.zeros(3), None, 0.0)
    assert not v.send and v.adopt is None and "waiting" in v.hold
    v = sync.check(np.zeros(3), (here, 0.1), 0.1)
    assert not v.send and np.allclose(v.adopt, here)
    v = sync.check(here, (here + 0.01, 0.2), 0.2)  # still moving: the wait starts again
    assert not v.send
    v = sync.check(here, (here + 0.01, 0.45), 0.45)
    assert not v.send and v.hold  # 0.25 s still: not yet
    v = sync.check(here, (here + 0.01, 0.55), 0.55)
    assert not v.send and v.hold == "" and np.allclose(v.adopt, here + 0.01)
    v = sync.check(here + 0.01, (here + 0.01, 0.56), 0.56)
    assert v.send and v.adopt is None and v.hold == ""


def _following(sync, q):
    for t in (0.0, 0.1, 0.5):
        sync.check(q, (q, t), t)
    assert sync.state == "following"


def test_lag_is_not_divergence_but_a_lasting_gap_is():
    sync = RobotSync(NAMES, 0.2, 0.3)
    q = np.zeros(3)
    _following(sync, q)
    far = np.array([0.0, 0.3, 0.0])
    assert sync.check(far, (q, 1.0), 1.0).send  # 0.3 rad apart, but only just
    assert sync.check(far, (q, 1.2), 1.2).send
    v = sync.check(far, (q, 1.31), 1.31)
    assert not v.send and "from the twin at b" in v.hold and "17°" in v.hold
    assert np.allclose(v.adopt, q)  # the twin takes the robot's position again
    # A gap that closes in time resets the clock.
    sync2 = RobotSync(NAMES, 0.2, 0.3)
    _following(sync2, q)
    assert sync2.check(far, (q, 1.0), 1.0).send
    assert sync2.check(q, (q, 1.2), 1.2).send
    assert sync2.check(far, (q, 1.4), 1.4).send  # the clock started again at 1.4


def test_stale_or_broken_joint_states_hold():
    sync = RobotSync(NAMES, 0.2, 0.3)
    q = np.zeros(3)
    _following(sync, q)
    assert sync.check(q, None, 0.8).send  # 0.3 s since the last: not stale yet
    v = sync.check(q, None, 1.1)
    assert not v.send and "no joint states" in v.hold
    v = sync.check(q, (np.array([np.nan, 0, 0]), 1.2), 1.2)  # NaN is no joint state either
    assert not v.send
    v = sync.check(q, (np.zeros(2), 1.3), 1.3)  # nor a vector of the wrong length
    assert not v.send


# --- in the controller -----------------------------------------------------------------------------
class StandInRobot(RobotOutput):
    """A stand-in for a real robot controller (none can run here): it reports its joints, follows
    each command with a lag, and can be made stuck or silent."""

    SCHEME, TITLE = "standin", "test robot"
    instances: list = []

    def __init__(self, start):
        super().__init__("stand-in robot")
        self.q = np.array(start, dtype=float)
        self.stuck = False
        self.silent = False
        self.delivered: list[np.ndarray] = []
        self._guard = threading.Lock()
        StandInRobot.instances.append(self)

    @classmethod
    def create(cls, values, context):
        return cls(START)

    def connect(self):
        self._set_state("connected")

    def close(self):
        self._set_state("disconnected")

    def _deliver(self, command):
        with self._guard:
            self.delivered.append(np.array(command.q))
            if not self.stuck:
                self.q = self.q + 0.5 * (np.asarray(command.q) - self.q)

    def _halt(self):
        pass

    def reported_joints(self):
        return None if self.silent else self.q.copy()


START = [0.3, -1.2, 1.0, -1.4, -1.57, 0.2]  # the UR3 somewhere other than home, inside its limits


@pytest.fixture
def standin(monkeypatch):
    declared = registry._declared

    def with_standin(kind):
        found = declared(kind)
        if kind == "output":
            found["standin"] = f"{__name__}:StandInRobot"
        return found

    monkeypatch.setattr(registry, "_declared", with_standin)
    registry._cache.clear()
    StandInRobot.instances.clear()
    yield
    registry._cache.clear()


def _wait(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def test_a_real_robot_is_sent_nothing_until_the_twin_starts_from_it(controller, standin):
    c = controller
    assert not np.allclose(c.pipeline.q, START)
    c.use_output("standin")
    assert _wait(lambda: c.robot_output.name == "stand-in robot")
    robot = StandInRobot.instances[-1]
    assert c.robot_spec == "standin" and not c.robot_output.simulated
    assert _wait(lambda: len(robot.delivered) > 20)
    # The first command the robot ever received is where it already was: no jump to home.
    assert np.allclose(robot.delivered[0], START, atol=1e-6)
    assert np.allclose(c.pipeline.q, START, atol=1e-3)
    assert c.status().hold_reason in ("not engaged", "")


def test_a_stuck_robot_makes_the_arm_hold_and_the_twin_follow_it(controller, standin):
    c = controller
    c.use_output("standin")
    robot = None
    assert _wait(lambda: StandInRobot.instances and len(StandInRobot.instances[-1].delivered) > 5)
    robot = StandInRobot.instances[-1]
    robot.stuck = True
    robot.q = np.array(START) + np.array([0.0, -0.35, 0.0, 0.0, 0.0, 0.0])  # pushed away and held there
    assert _wait(lambda: "from the twin at shoulder_lift_joint" in c.pipeline.robot_hold)
    sent = len(robot.delivered)
    time.sleep(0.1)
    assert len(robot.delivered) == sent  # holding: nothing is sent
    # Once the robot has been still, the twin starts again from where it is.
    assert _wait(lambda: c.pipeline.robot_hold == "" and len(robot.delivered) > sent)
    assert np.allclose(robot.delivered[sent], robot.q, atol=1e-6)


def test_silent_joint_states_hold(controller, standin):
    c = controller
    c.use_output("standin")
    assert _wait(lambda: StandInRobot.instances and len(StandInRobot.instances[-1].delivered) > 5)
    robot = StandInRobot.instances[-1]
    robot.silent = True
    assert _wait(lambda: "no joint states" in c.pipeline.robot_hold)
    assert _wait(lambda: "no joint states" in c.status().hold_reason)  # and the window is told


def test_a_robot_outside_the_limits_is_never_commanded(controller, standin, monkeypatch):
    c = controller
    outside = list(START)
    outside[1] = -3.2  # beyond the UR3 profile's shoulder lift limit
    monkeypatch.setattr(StandInRobot, "create", classmethod(lambda cls, v, ctx: cls(outside)))
    c.use_output("standin")
    assert _wait(lambda: "outside the profile's limits" in c.pipeline.robot_hold)
    time.sleep(0.2)
    assert StandInRobot.instances[-1].delivered == []


def test_outputs_that_cannot_be_built_say_why_and_change_nothing(controller):
    c = controller
    with pytest.raises(ValueError, match="is not a robot output this build has"):
        c.use_output("teleporter://x")
    with pytest.raises(ValueError, match="is not a gripper this build has"):
        c.use_gripper("claw")
    assert c.robot_spec == "twin" and c.robot_output.simulated
    c.trip_estop()
    with pytest.raises(ValueError, match="reset the E-stop first"):
        c.use_output("twin")
