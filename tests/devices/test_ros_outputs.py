"""ROS robot outputs and Baxter's gripper through rosbridge (roslibpy), against a
rosbridge-protocol stand-in on 127.0.0.1 (telesim_gui/testing/rosbridge_server.py). Bounded waits."""

from __future__ import annotations

import json
import random
import time

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.ros import bridge, robot_output
from telesim_gui.core.messages.command import GripperCommand, JointCommand
from telesim_gui.testing.rosbridge_server import RosbridgeServer
from tests.devices.test_ros_source import wait_until

UR3_Q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6]
BAXTER_Q = [0.01, -0.55, 0.02, 0.75, 0.03, 1.26, 0.04]


@pytest.fixture(autouse=True)
def quick_bridge(monkeypatch):
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.1)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.3)


@pytest.fixture
def server():
    with RosbridgeServer() as srv:
        yield srv


@pytest.fixture
def opened():
    drivers = []

    def open_driver(kind: str, spec: str, profile: str = "ur3_t42"):
        loaded = load_profile(profile, deep=False)
        driver = registry.open_driver(kind, spec, DriverContext(loaded.profile))
        drivers.append(driver)
        driver.connect()
        wait_until(lambda: driver.status().state == "connected")
        return driver

    yield open_driver
    for driver in drivers:
        driver.close()


def command(q, t=0.0, position=0.0, force=40.0) -> JointCommand:
    return JointCommand(t=t, q=np.array(q), engaged=True, gripper=GripperCommand(position, force))


def published(server, topic, count=1):
    return wait_until(lambda: len(m := server.messages(topic)) >= count and m)


def test_forward_position_sends_the_joints_in_profile_order(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}")
    topic = "/forward_position_controller/commands"
    advertise = wait_until(lambda: server.ops("advertise", topic))[0]
    assert advertise["type"] == "std_msgs/Float64MultiArray"
    output.send(command(UR3_Q))
    msg = published(server, topic)[-1]
    assert msg["data"] == UR3_Q and msg["layout"] == {"dim": [], "data_offset": 0}


def test_joint_trajectory_is_one_point_with_names_and_time(server, opened):
    topic = "/scaled_joint_trajectory_controller/joint_trajectory"
    output = opened("output", f"ros://127.0.0.1:{server.port}?controller=joint_trajectory&topic={topic}")
    assert wait_until(lambda: server.ops("advertise", topic))[0]["type"] == "trajectory_msgs/JointTrajectory"
    output.send(command(UR3_Q))
    msg = published(server, topic)[-1]
    assert msg["joint_names"] == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                  "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    [point] = msg["points"]
    assert point["positions"] == UR3_Q
    assert point["time_from_start"] == {"secs": 0, "nsecs": 50_000_000}  # trajectory_time_s
    assert "header" not in msg  # a zero stamp: start now (and ROS 2 takes no ROS 1 fields)


def test_baxter_joint_command_is_position_mode_on_its_limb(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}", profile="baxter:left")
    topic = "/robot/limb/left/joint_command"
    assert wait_until(lambda: server.ops("advertise", topic))[0]["type"] == "baxter_core_msgs/JointCommand"
    output.send(command(BAXTER_Q))
    msg = published(server, topic)[-1]
    assert msg == {"mode": 1, "command": BAXTER_Q,
                   "names": ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]}


def test_baxter_is_told_its_command_timeout_on_every_connection(server, opened, monkeypatch):
    # Baxter holds its joints once commands stop for this long: the robot's own guard for when
    # this program dies. Another program may have raised it; every connection sets it again.
    monkeypatch.setattr(robot_output, "COMMAND_TIMEOUT_EVERY_S", 0.2)
    output = opened("output", f"ros://127.0.0.1:{server.port}", profile="baxter:left")
    topic = "/robot/limb/left/joint_command_timeout"
    assert wait_until(lambda: server.ops("advertise", topic))[0]["type"] == "std_msgs/Float64"
    assert published(server, topic)[0] == {"data": robot_output.BAXTER_COMMAND_TIMEOUT_S}
    assert robot_output.BAXTER_COMMAND_TIMEOUT_S == 0.2  # Baxter's default, 5 Hz
    published(server, topic, 2)  # said again: rosbridge does not latch it for a late subscriber
    server.stop()
    wait_until(lambda: output.status().state == "error")
    server.clear()
    server.start()
    wait_until(lambda: output.status().state == "connected")
    assert published(server, topic)[0] == {"data": 0.2}  # a restarted robot is told again


def test_other_controllers_have_no_command_timeout_to_set(server, opened):
    opened("output", f"ros://127.0.0.1:{server.port}")
    wait_until(lambda: server.ops("advertise", "/forward_position_controller/commands"))
    time.sleep(0.1)
    assert not [op for op in server.ops("advertise") if op["topic"].endswith("_timeout")]


def test_publishing_is_rate_limited_and_the_latest_wins(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}?rate=20")
    topic = "/forward_position_controller/commands"
    for i in range(200):
        output.send(command([i * 0.001] * 6, t=i * 0.002))
    wait_until(lambda: server.messages(topic) and server.messages(topic)[-1]["data"][0] == pytest.approx(0.199))
    assert len(server.messages(topic)) < 50
    assert output.status().sent == 200


def joint_state(names, positions) -> dict:
    return {"header": {"stamp": {"secs": 1, "nsecs": 0}}, "name": names, "position": positions,
            "velocity": [], "effort": []}


def test_joint_states_are_read_back_by_name(server, opened, monkeypatch):
    output = opened("output", f"ros://127.0.0.1:{server.port}")
    wait_until(lambda: server.subscribers("/joint_states"))
    assert server.ops("subscribe", "/joint_states")[0]["type"] == "sensor_msgs/JointState"
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    server.publish("/joint_states", joint_state(names[1:], UR3_Q[1:]))  # the first one missing
    wait_until(lambda: len(output._joints) == 5)
    assert output.reported_joints() is None
    pairs = list(zip(names, UR3_Q, strict=True)) + [("finger_1_joint", 0.3), ("finger_2_joint", 0.4)]
    random.Random(6).shuffle(pairs)
    server.publish("/joint_states", joint_state([n for n, _ in pairs], [p for _, p in pairs]))
    reported = wait_until(lambda: (q := output.reported_joints()) is not None and [q])[0]
    np.testing.assert_allclose(reported, UR3_Q)

    monkeypatch.setattr(robot_output, "STALE_S", 0.15)
    wait_until(lambda: output.reported_joints() is None)  # nothing newer: stale

    server.publish("/joint_states", joint_state(names[:5], UR3_Q[:5]))  # one arm joint missing
    server.publish("/joint_states", joint_state(names, [1.0, 2.0, "x", 4.0, 5.0, 6.0]))
    wait_until(lambda: output.status().counts.get("joint_state_wrong_type"))
    assert output.reported_joints() is None


def test_the_e_stop_holds_where_the_robot_is_and_stops_publishing(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}", profile="baxter")
    topic = "/robot/limb/right/joint_command"
    names = ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"]
    wait_until(lambda: server.subscribers("/robot/joint_states"))
    output.send(command(BAXTER_Q))
    published(server, topic)
    actual = [0.0, -0.5, 0.0, 0.7, 0.0, 1.2, 0.0]
    server.publish("/robot/joint_states", joint_state(names, actual))
    wait_until(lambda: output.reported_joints() is not None)

    output.stop()
    assert output.status().state == "stopped"
    hold = published(server, topic, 2)[-1]
    assert hold["command"] == actual and hold["mode"] == 1
    count = len(server.messages(topic))
    for i in range(20):
        output.send(command(BAXTER_Q, t=i))
    time.sleep(0.1)  # a rate-limited period or ten: nothing may appear
    assert len(server.messages(topic)) == count

    output.resume()
    output.send(command(BAXTER_Q, t=99))
    assert published(server, topic, count + 1)[-1]["command"] == BAXTER_Q


def test_bridge_down_is_an_error_and_back_the_commands_flow(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}")
    topic = "/forward_position_controller/commands"
    server.stop()
    wait_until(lambda: output.status().state == "error")
    assert f"127.0.0.1:{server.port}" in output.status().last_error
    output.send(command(UR3_Q))  # not delivered, and never queued for later
    server.clear()
    server.start()
    wait_until(lambda: output.status().state == "connected")
    wait_until(lambda: server.ops("advertise", topic))  # advertised again
    assert output.status().counts["reconnects"] == 1
    assert server.messages(topic) == []  # the command sent while it was down never arrives
    output.send(command(UR3_Q))
    assert published(server, topic)[-1]["data"] == UR3_Q


def gripper_ops(server, topic="/robot/end_effector/right_gripper/command", command=None):
    msgs = server.messages(topic)
    return [m for m in msgs if command is None or m["command"] == command]


def test_baxter_gripper_configures_and_goes_the_right_way(server, opened):
    gripper = opened("gripper", f"ros://127.0.0.1:{server.port}", profile="baxter")
    [configure] = wait_until(lambda: gripper_ops(server, command="configure"))
    assert configure["id"] == 65538
    assert json.loads(configure["args"]) == {"velocity": 50.0, "moving_force": 40.0,
                                             "holding_force": 30.0, "dead_zone": 5.0}
    # The profile's command: 0 open … 100 closed (as the grip); Baxter's go: 100 open … 0 closed.
    for position, expected in ((100.0, 0.0), (0.0, 100.0), (25.0, 75.0)):
        gripper.send(GripperCommand(position, 40.0), 0.0)
        wait_until(lambda expected=expected: (go := gripper_ops(server, command="go"))
                   and json.loads(go[-1]["args"]) == {"position": expected})

    count = len(gripper_ops(server, command="go"))
    for _ in range(100):  # the same position at 500 Hz: no new "go"
        gripper.send(GripperCommand(25.0, 40.0), 0.0)
    time.sleep(0.15)
    assert len(gripper_ops(server, command="go")) == count

    gripper.send(GripperCommand(25.0, 20.0), 0.0)  # a lower force limit: configured again
    wait_until(lambda: len(gripper_ops(server, command="configure")) == 2)
    args = json.loads(gripper_ops(server, command="configure")[-1]["args"])
    assert args["moving_force"] == 20.0 and args["holding_force"] == 20.0  # never above the limit


def test_baxter_gripper_reads_its_state_back_in_command_units(server, opened):
    gripper = opened("gripper", f"ros://127.0.0.1:{server.port}", profile="baxter:left")
    state_topic = "/robot/end_effector/left_gripper/state"
    wait_until(lambda: server.subscribers(state_topic))
    assert server.ops("subscribe", state_topic)[0]["type"] == "baxter_core_msgs/EndEffectorState"
    server.publish(state_topic, {"id": 65538, "position": 100.0, "force": 0.0, "calibrated": 1})
    wait_until(lambda: gripper.position_and_load() == (0.0, 0.0))  # 100 % open = command_min
    server.publish(state_topic, {"id": 65538, "position": 20.0, "force": 35.0, "calibrated": 1})
    wait_until(lambda: gripper.position_and_load() == (pytest.approx(80.0), 35.0))
    gripper.stop()  # the E-stop: Baxter's "stop", the fingers stay where they are
    assert gripper.status().state == "stopped"
    wait_until(lambda: gripper_ops(server, "/robot/end_effector/left_gripper/command", "stop"))


def test_outputs_share_the_bridge_and_close_promptly(server, opened):
    output = opened("output", f"ros://127.0.0.1:{server.port}", profile="baxter")
    gripper = opened("gripper", f"ros://127.0.0.1:{server.port}", profile="baxter")
    assert server.clients == 1
    gripper.close()
    assert gripper.status().state == "disconnected" and gripper.position_and_load() == (None, None)
    output.send(command(BAXTER_Q))
    published(server, "/robot/limb/right/joint_command")
    output.close()
    assert output.status().state == "disconnected" and output.reported_joints() is None
    wait_until(lambda: server.clients == 0)
