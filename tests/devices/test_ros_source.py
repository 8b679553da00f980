"""ROS pose source through rosbridge (roslibpy), against a rosbridge-protocol stand-in on
127.0.0.1 (telesim_gui/testing/rosbridge_server.py). Every wait is bounded."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.ros import bridge, messages, pose_source
from telesim_gui.core.devices.ros.pose_source import RosPoseSource
from telesim_gui.testing.rosbridge_server import RosbridgeServer

POSE = {"position": {"x": 0.31, "y": -0.12, "z": 0.25},
        "orientation": {"x": 0.0, "y": 0.7071068, "z": 0.0, "w": 0.7071068}}


def stamped(secs=0, nsecs=0, pose=POSE) -> dict:
    return {"header": {"seq": 1, "stamp": {"secs": secs, "nsecs": nsecs}, "frame_id": "world"},
            "pose": pose}


def wait_until(condition, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not (value := condition()):
        assert time.monotonic() < deadline, f"timed out waiting for {condition}"
        time.sleep(0.005)
    return value


@pytest.fixture(autouse=True)
def quick_bridge(monkeypatch):
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.1)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.3)
    monkeypatch.setattr(bridge, "CONNECT_TIMEOUT_S", 0.5)


@pytest.fixture
def server():
    with RosbridgeServer() as srv:
        yield srv


@pytest.fixture
def opened():
    sources = []

    def open_source(spec: str) -> RosPoseSource:
        context = DriverContext(load_profile("ur3_t42", deep=False).profile)
        source = registry.open_driver("source", spec, context)
        sources.append(source)
        source.connect()
        return source

    yield open_source
    for source in sources:
        source.close()


def connected(source, server, *topics) -> None:
    wait_until(lambda: source.status().state == "connected")
    for topic in topics:
        wait_until(lambda topic=topic: server.subscribers(topic))


def next_sample(source, before, server, topic, msg):
    server.publish(topic, msg)
    return wait_until(lambda: (s := source.latest()) is not None and s is not before and s)


def test_a_typed_posestamped_topic_and_a_trigger_become_samples(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/right/pose?trigger=/right_hand/trigger&type=PoseStamped")
    connected(source, server, "/right/pose", "/right_hand/trigger")
    subscribes = {m["topic"]: m for m in server.ops("subscribe")}
    assert subscribes["/right/pose"]["type"] == "geometry_msgs/PoseStamped"
    assert subscribes["/right_hand/trigger"]["type"] == "std_msgs/Bool"

    server.publish("/right_hand/trigger", {"data": True})
    wait_until(lambda: source._grip_value == 1.0)
    before = time.monotonic()
    sample = next_sample(source, None, server, "/right/pose", stamped(100, 500_000_000))
    assert sample.t == pytest.approx(100.5)  # the header stamp
    np.testing.assert_allclose(sample.position, [0.31, -0.12, 0.25])
    np.testing.assert_allclose(sample.orientation, [0.0, 0.7071068, 0.0, 0.7071068])
    assert (sample.grip, sample.engage, sample.valid, sample.frame) == (1.0, True, True, "robot")
    assert sample.received >= before

    server.publish("/right_hand/trigger", {"data": False})
    wait_until(lambda: source._grip_value == 0.0)
    unstamped = next_sample(source, sample, server, "/right/pose", stamped(0, 0))
    assert unstamped.grip == 0.0
    assert unstamped.t == unstamped.received  # no stamp set: the time it arrived
    assert source.status().received == 2


def test_a_senseglove_closure_is_the_grip_and_an_engage_topic_gates(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/glove/pose?grip=/glove/closure"
                    "&engage=/glove/engage&frame=steamvr")
    connected(source, server, "/glove/pose", "/glove/closure", "/glove/engage")
    assert {m["topic"]: m.get("type") for m in server.ops("subscribe")}["/glove/closure"] == "std_msgs/Float32"
    sample = next_sample(source, None, server, "/glove/pose", stamped(1))
    assert (sample.grip, sample.engage, sample.frame) == (0.0, False, "steamvr")  # no engage yet

    server.publish("/glove/engage", {"data": True})
    for closure, grip in ((0.25, 0.25), (1.7, 1.0), (-0.3, 0.0), (0.6, 0.6)):
        server.publish("/glove/closure", {"data": closure})
        wait_until(lambda grip=grip: source._grip_value == pytest.approx(grip))
        sample = next_sample(source, sample, server, "/glove/pose", stamped(2))
        assert (sample.grip, sample.engage) == (pytest.approx(grip), True)


def test_malformed_and_non_finite_messages_are_dropped_and_counted(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/right/pose?trigger=/right_hand/trigger")
    connected(source, server, "/right/pose", "/right_hand/trigger")
    nan_text = ('{"op": "publish", "topic": "/right/pose", "msg": {"pose": {"position": '
                '{"x": NaN, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}}')
    server.publish("/right/pose", None, raw=nan_text)
    server.publish("/right/pose", {"pose": {"position": POSE["position"]}})
    server.publish("/right/pose", stamped(pose={**POSE, "position": {"x": "1", "y": 0, "z": 0}}))
    server.publish("/right/pose", 5)
    server.publish("/right/pose", {"header": {"stamp": "now"}, "pose": POSE})
    server.publish("/right_hand/trigger", {"data": "yes"})
    server.publish("/right_hand/trigger", {"data": float("inf")})
    expected = {"non_finite": 1, "missing_field": 1, "wrong_type": 2, "not_object": 1,
                "trigger_wrong_type": 2}
    wait_until(lambda: source.status().dropped == expected)
    assert source.latest() is None and source._grip_value == 0.0
    assert next_sample(source, None, server, "/right/pose", stamped(3)).t == 3.0  # still alive


def test_type_auto_lets_rosbridge_infer_and_reads_a_bare_pose(server, opened, monkeypatch):
    monkeypatch.setattr(pose_source, "AUTO_RETRY_S", 0.05)
    source = opened(f"ros://127.0.0.1:{server.port}/vive/pose?type=auto")
    connected(source, server, "/vive/pose")
    assert "type" not in server.ops("subscribe", "/vive/pose")[0]
    # rosbridge cannot infer a type before the topic has a publisher: it says so, and the
    # source asks again until a pose arrives.
    complaint = "Cannot infer topic type for topic /vive/pose as it is not yet advertised"
    server.publish("/vive/pose", None, raw=json.dumps({"op": "status", "level": "error", "msg": complaint}))
    wait_until(lambda: complaint in (source.status().last_error or ""))
    wait_until(lambda: len(server.ops("subscribe", "/vive/pose")) >= 3)
    sample = next_sample(source, None, server, "/vive/pose", POSE)
    np.testing.assert_allclose(sample.position, [0.31, -0.12, 0.25])
    assert sample.engage is True and sample.t == sample.received
    asked = len(server.ops("subscribe", "/vive/pose"))
    time.sleep(0.2)
    assert len(server.ops("subscribe", "/vive/pose")) <= asked + 1  # one may have been on its way


def test_bridge_down_is_an_error_naming_it_and_back_is_connected(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/right/pose?type=PoseStamped")
    connected(source, server, "/right/pose")
    server.stop()
    wait_until(lambda: source.status().state == "error")
    assert f"127.0.0.1:{server.port}" in source.status().last_error
    assert source.latest() is None
    server.clear()
    server.start()
    connected(source, server, "/right/pose")  # re-subscribed before "connected"
    assert server.ops("subscribe", "/right/pose")[0]["type"] == "geometry_msgs/PoseStamped"
    assert next_sample(source, None, server, "/right/pose", stamped(7)).t == 7.0


def test_no_bridge_is_an_error_naming_host_and_port(opened):
    with RosbridgeServer() as spare:  # a port nobody listens on once this closes
        port = spare.port
    source = opened(f"ros://127.0.0.1:{port}/right/pose")
    wait_until(lambda: source.status().state == "error")
    assert f"127.0.0.1:{port}" in source.status().last_error


def test_sources_share_one_connection_and_close_promptly(server, opened):
    right = opened(f"ros://127.0.0.1:{server.port}/right/pose")
    left = opened(f"ros://127.0.0.1:{server.port}/left/pose")
    connected(right, server, "/right/pose")
    connected(left, server, "/left/pose")
    assert server.clients == 1
    right.close()
    assert right.status().state == "disconnected" and right.latest() is None
    wait_until(lambda: server.ops("unsubscribe", "/right/pose"))
    assert next_sample(left, None, server, "/left/pose", stamped(4)).t == 4.0
    left.close()
    wait_until(lambda: server.clients == 0)
    right.connect()  # a new connection after the old one closed (the reactor keeps running)
    connected(right, server, "/right/pose")
    assert next_sample(right, None, server, "/right/pose", stamped(5)).t == 5.0


def test_spec_round_trip_and_defaults():
    values = RosPoseSource.parse_spec("ros://robot.local/right/pose?trigger=/right_hand/trigger")
    assert values["port"] == 9090 and values["topic"] == "/right/pose"
    assert values["msg_type"] == "auto" and values["engage"] is None  # auto: Pose and PoseStamped
    spec = "ros://robot.local:9090/right/pose?trigger=/right_hand/trigger&grip=/g&type=Pose"
    assert RosPoseSource.format_spec(RosPoseSource.parse_spec(spec)) == spec
    with pytest.raises(ValueError, match="type"):
        RosPoseSource.parse_spec("ros://h/p?type=Twist")


def test_the_message_readers_never_raise():
    for bad in (None, [], "x", {"pose": None}, {"header": 3, "pose": POSE},
                {"position": {"x": 1e999, "y": 0, "z": 0}, "orientation": POSE["orientation"]}):
        assert messages.read_pose(bad) in messages.DROP_REASONS
    ros2 = messages.read_pose({"header": {"stamp": {"sec": 2, "nanosec": 250_000_000}}, "pose": POSE})
    assert ros2.stamp == pytest.approx(2.25)
    assert messages.read_fraction({"data": math.nan}) == "non_finite"
    assert messages.read_joint_state({"name": ["a"], "position": [1.0, 2.0]}) == "bad_value"


def test_the_module_loads_without_importing_roslibpy():
    code = ("import sys; import telesim_gui.core.devices.ros.pose_source, "
            "telesim_gui.core.devices.ros.robot_output, telesim_gui.core.devices.ros.baxter_gripper; "
            "assert 'roslibpy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=30)
    assert RosPoseSource.REQUIRES == ("roslibpy",) and "telesim-gui[ros]" in RosPoseSource.INSTALL_HINT
