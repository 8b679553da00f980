"""The ROS drivers against a real ROS 1 (Debian's rosmaster) and the real rosbridge_suite 0.11.17,
with rospy nodes like TELESIM's: its VR publisher (bare Pose on RightHand/pose) and a robot that
echoes its commands as joint states. Skipped, saying what to install, where ROS is absent
(ros_world.py: TELESIM_ROSBRIDGE_SRC and Debian's ROS 1 packages).

The app's side is the headless rig (core/rig), as `telesim-gui run` builds it, with the window's
gate (windowed): nothing moves until the test engages, as the experimenter would.
"""

from __future__ import annotations

import logging
import time
from contextlib import ExitStack

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.ros import bridge
from telesim_gui.core.rig.build import open_rig
from telesim_gui.core.rig.plan import RigPlan
from tests.ros1 import ros_world

pytestmark = pytest.mark.skipif(ros_world.missing() is not None, reason=str(ros_world.missing()))
WAIT_S = 30.0  # generous: a loaded 2-core machine runs ROS, rosbridge, the twin and the test
MOVED_RAD = 0.005


def wait_until(condition, timeout=WAIT_S, what=""):
    deadline = time.monotonic() + timeout
    while not (value := condition()):
        assert time.monotonic() < deadline, f"timed out waiting for {what() if callable(what) else what or condition}"
        time.sleep(0.02)
    return value


@pytest.fixture(autouse=True)
def quick_bridge(monkeypatch):
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.2)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.5)


@pytest.fixture(scope="module")
def loaded():
    return load_profile("ur3_t42", deep=False)


@pytest.fixture(scope="module")
def world(tmp_path_factory, loaded):
    from telesim_gui.core.motion.pipeline import MotionPipeline

    home = MotionPipeline(loaded).kin.home
    ros = ros_world.RosWorld(tmp_path_factory.mktemp("ros1"))
    try:
        ros.start_master()
        ros.start_bridge()
        ros.start_node("vr_publisher")
        ros.start_node("echo_robot", ",".join(loaded.profile.arm.joint_names),
                       ",".join(f"{q:.6f}" for q in home))
        yield ros
    finally:
        ros.close()


def plan(world, source_query="preset=telesim", output_query="") -> RigPlan:
    address = f"127.0.0.1:{world.bridge_port}"
    return RigPlan(rate_hz=500.0, source=f"ros://{address}?{source_query}",
                   output=f"ros://{address}{output_query}", gripper="sim", windowed=True)


class Watch:
    """The commands the rig releases, and the window's Engage, done on the pipeline's thread."""

    def __init__(self, rig) -> None:
        self.rig, self.commands = rig, []
        rig.runner.handle_command = lambda function: function()
        rig.runner.sinks.append(self.commands.append)

    def engage(self) -> None:
        self.rig.runner.post(lambda: self.rig.pipeline.set_operator_enabled(True))

    def ready(self) -> bool:
        """Poses flow, the robot's joint states came back, and nothing holds the arm."""
        rig = self.rig
        return (rig.runner.source.status().received > 0 and rig.feed.robot.reported_joints() is not None
                and rig.pipeline.robot_hold == "")

    def engaged_moves(self, since: int) -> bool:
        engaged = [c.q for c in self.commands[since:] if c.engaged]
        return len(engaged) > 1 and float(np.max(np.abs(engaged[-1] - engaged[0]))) > MOVED_RAD


def engage_and_drive(watch: Watch) -> None:
    wait_until(watch.ready, what="poses, joint states and no hold")
    since = len(watch.commands)
    watch.engage()
    wait_until(lambda: watch.engaged_moves(since), what="the twin following TELESIM's publisher")


def test_telesims_publisher_drives_the_twin_and_the_robot_echoes_the_commands(world, loaded):
    with ExitStack() as stack:
        rig = open_rig(loaded, plan(world), stack)
        watch = Watch(rig)
        rig.runner.start()
        wait_until(lambda: rig.feed.robot.reported_joints() is not None, what="the robot's joint states")
        start = rig.feed.robot.reported_joints()
        engage_and_drive(watch)
        source = rig.runner.source
        assert (source.topic, source.msg_type, source.frame) == ("/RightHand/pose", "auto", "steamvr")
        assert source.never_connected is None and source.status().last_error is None
        # The robot only echoes what it was commanded: joints that moved came back from it.
        robot = rig.feed.robot
        wait_until(lambda: float(np.max(np.abs(robot.reported_joints() - start))) > MOVED_RAD,
                   what="the robot's joint states following the commands")
        assert robot.status().counts.get("published", 0) > 0 and robot.never_connected is None


def test_a_typed_subscription_rosbridge_refuses_is_said_with_its_words(world, loaded):
    with ExitStack() as stack:
        rig = open_rig(loaded, plan(world, "preset=telesim&type=PoseStamped"), stack)
        source = rig.runner.source
        wait_until(lambda: source.never_connected, what="the refusal")
        said = source.status().last_error
        assert "refused the subscription to /RightHand/pose" in said
        assert "already established with type geometry_msgs/Pose" in said and "type=auto" in said
        assert source.never_connected == said and source.status().received == 0


def test_an_unreachable_bridge_is_said_for_source_and_output(world, loaded):
    nobody = ros_world.free_port()
    with ExitStack() as stack:
        rig = open_rig(loaded, RigPlan(source=f"ros://rosbridge.invalid:{world.bridge_port}?preset=telesim",
                                       output=f"ros://127.0.0.1:{nobody}", gripper="sim", windowed=True), stack)
        source, robot = rig.runner.source, rig.feed.robot
        wait_until(lambda: source.never_connected and robot.never_connected,
                   what=lambda: f"both saying it: {source.status()} {robot.status()}")
        assert f"cannot reach rosbridge at rosbridge.invalid:{world.bridge_port}" in source.never_connected
        assert f"cannot reach rosbridge at 127.0.0.1:{nobody}" in robot.never_connected
        assert source.status().state == "error" and robot.status().state == "error"


def test_a_rosbridge_restart_holds_until_a_fresh_engage_and_prints_no_traceback(world, loaded, capfd, caplog):
    caplog.set_level(logging.WARNING)
    with ExitStack() as stack:
        # Commands at the pipeline's rate: a write racing the bridge's death is all but certain.
        rig = open_rig(loaded, plan(world, output_query="?rate=500"), stack)
        watch = Watch(rig)
        rig.runner.start()
        engage_and_drive(watch)
        source, robot, pipeline = rig.runner.source, rig.feed.robot, rig.pipeline

        world.kill("rosbridge")
        wait_until(lambda: source.status().state == "error" and robot.status().state == "error",
                   what="both drivers saying the bridge is gone")
        assert "lost the connection to rosbridge" in source.status().last_error
        wait_until(lambda: not pipeline.clutch.engaged, what="the hold")

        world.start_bridge()
        wait_until(lambda: source.status().state == "connected" and robot.status().state == "connected",
                   what="both drivers back")
        wait_until(watch.ready, what="poses and joint states again")
        back = len(watch.commands)
        flowing = source.status().received
        wait_until(lambda: source.status().received > flowing + 20, what="20 more poses")
        assert not any(c.engaged for c in watch.commands[back:])  # no engage: no motion
        assert not pipeline.clutch.engaged

        engage_and_drive(watch)  # the deliberate act
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Disconnected" not in err, err
    noise = [r for r in caplog.records if r.levelno >= logging.ERROR
             and r.name.split(".")[0] in ("twisted", "autobahn", "roslibpy")]
    assert not noise, [r.getMessage() for r in noise]
