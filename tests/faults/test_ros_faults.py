"""What the ROS drivers say when something is wrong, against the rosbridge-protocol stand-in on
127.0.0.1 (the same cases against the real rosbridge: tests/ros1/). rosbridge refuses an op in
its log, published on /rosout, in the words tests/ros1 saw rosbridge 0.11.17 write; the stand-in
publishes those words as rosbridge would. Every wait is bounded."""

from __future__ import annotations

import threading

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.ros import bridge, pose_source
from telesim_gui.core.devices.ros.pose_source import RosPoseSource
from telesim_gui.core.motion.pipeline import MotionPipeline
from telesim_gui.core.motion.runner import PipelineRunner
from tests.devices.test_ros_source import POSE, connected, wait_until

try:
    from telesim_gui.testing.rosbridge_server import RosbridgeServer
except ImportError:  # before it moved
    from tests.support.rosbridge_server import RosbridgeServer

CONFLICT = ("Tried to register topic /RightHand/pose with type geometry_msgs/PoseStamped but it is "
            "already established with type geometry_msgs/Pose")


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
    drivers = []

    def open_driver(spec: str, kind: str = "source"):
        driver = registry.open_driver(kind, spec, DriverContext(load_profile("ur3_t42", deep=False).profile))
        drivers.append(driver)
        driver.connect()
        return driver

    yield open_driver
    for driver in drivers:
        driver.close()


def rosout_line(op_id: str, words: str, op: str = "subscribe") -> dict:
    """A rosgraph_msgs/Log as rosbridge 0.11.17 writes a refused op (level 8: ERROR)."""
    return {"header": {"stamp": {"secs": 1, "nsecs": 0}}, "level": 8, "name": "/rosbridge_websocket",
            "msg": f"[Client 0] [id: {op_id}] {op}: {words}", "file": "protocol.py", "function": "log",
            "line": 200, "topics": ["/rosout"]}


def subscription_id(server, topic: str) -> str:
    return wait_until(lambda: server.ops("subscribe", topic))[0]["id"]


def test_a_refused_subscription_is_said_in_rosbridges_words_with_what_to_do(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/RightHand/pose?type=PoseStamped")
    connected(source, server, "/RightHand/pose", "/rosout")
    op_id = subscription_id(server, "/RightHand/pose")
    # Another program's refusal on the same rosbridge, same topic: not ours, not said.
    server.publish("/rosout", rosout_line("telesim-1-99:subscribe:/RightHand/pose", CONFLICT))
    server.publish("/rosout", rosout_line(op_id, CONFLICT))
    said = wait_until(lambda: source.status().last_error)
    assert said == (f"rosbridge at 127.0.0.1:{server.port} refused the subscription to /RightHand/pose: "
                    f"{CONFLICT} (type=auto takes whatever type the publisher sends)")
    assert source.never_connected == said
    server.publish("/RightHand/pose", POSE)
    wait_until(lambda: source.status().received)
    assert source.never_connected is None  # a pose came after all


def test_a_status_op_naming_our_subscription_is_a_refusal_too(server, opened):
    source = opened(f"ros://127.0.0.1:{server.port}/glove/pose?engage=/glove/engage")
    connected(source, server, "/glove/engage")
    op_id = subscription_id(server, "/glove/engage")
    server.publish("/glove/engage", None, raw=(
        f'{{"op": "status", "level": "error", "id": "{op_id}", "msg": "subscribe: '
        f'Unable to load the manifest for package std_msgs"}}'))
    said = wait_until(lambda: source.status().last_error)
    assert said.endswith("refused the subscription to /glove/engage: "
                         "subscribe: Unable to load the manifest for package std_msgs")


def test_a_topic_that_never_publishes_is_said_after_a_while(server, opened, monkeypatch):
    monkeypatch.setattr(pose_source, "NO_POSE_S", 0.3)
    source = opened(f"ros://127.0.0.1:{server.port}/RightHand/pose?type=Pose")
    connected(source, server, "/RightHand/pose")
    said = wait_until(lambda: source.status().last_error)
    assert said.startswith("no pose on /RightHand/pose in 0.3 s since connecting to rosbridge at 127.0.0.1:")
    assert source.status().state == "connected" and source.never_connected == said


def test_an_unreachable_bridge_is_never_connected_for_source_and_output(opened):
    with RosbridgeServer() as spare:  # a port nobody listens on once this closes
        port = spare.port
    source = opened(f"ros://127.0.0.1:{port}?preset=telesim")
    robot = opened(f"ros://127.0.0.1:{port}", kind="output")
    for driver in (source, robot):
        said = wait_until(lambda driver=driver: driver.never_connected)
        assert said.startswith(f"cannot reach rosbridge at 127.0.0.1:{port}")
        assert driver.status().state == "error"


def test_a_bridge_that_answers_is_not_never_connected(server, opened):
    robot = opened(f"ros://127.0.0.1:{server.port}", kind="output")
    wait_until(lambda: robot.status().state == "connected")
    assert robot.never_connected is None


def test_the_telesim_preset_takes_vr_publish_as_it_is():
    values = RosPoseSource.parse_spec("ros://vr-pc:9090?preset=telesim")
    source = RosPoseSource(**values)
    assert (source.topic, source.trigger, source.msg_type, source.frame) == (
        "/RightHand/pose", "/RightHand/trigger", "auto", "steamvr")
    left = RosPoseSource(**RosPoseSource.parse_spec(
        "ros://vr-pc:9090/LeftHand/pose?preset=telesim&trigger=/LeftHand/trigger"))
    assert (left.topic, left.trigger, left.frame) == ("/LeftHand/pose", "/LeftHand/trigger", "steamvr")
    with pytest.raises(ValueError, match="preset"):
        RosPoseSource.parse_spec("ros://vr-pc?preset=teleop")


def test_the_watchdog_is_a_setting_of_the_source_with_a_network_default():
    assert RosPoseSource().watchdog_s == pytest.approx(pose_source.WATCHDOG_MS / 1000) == 0.3
    assert RosPoseSource(**RosPoseSource.parse_spec("ros://h?watchdog=150")).watchdog_s == 0.15
    for bad in ("0", "-5", "soon"):
        with pytest.raises(ValueError, match="watchdog"):
            RosPoseSource(**RosPoseSource.parse_spec(f"ros://h?watchdog={bad}"))
    source = RosPoseSource()
    source.configure(watchdog_ms=500)
    with pytest.raises(ValueError, match="watchdog"):
        source.configure(watchdog_ms=0)
    assert source.watchdog_s == 0.5


class Stream:
    """Poses on a topic every 20 ms from a thread of the test, until paused or stopped."""

    def __init__(self, server, topic: str) -> None:
        self.server, self.topic = server, topic
        self.flowing, self.done = threading.Event(), threading.Event()
        self.flowing.set()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self.done.wait(0.02):
            if self.flowing.is_set():
                self.server.publish(self.topic, POSE)

    def stop(self) -> None:
        self.done.set()
        self._thread.join(timeout=5)


def test_the_pipeline_holds_after_the_sources_own_silence_not_its_100_ms(server, opened):
    # 1 s for this source: a 0.3 s stall (rosbridge under load stalls 130-140 ms) keeps the arm
    # bound; a 3 s one holds it, and poses that come back do not bind it again by themselves.
    source = opened(f"ros://127.0.0.1:{server.port}/RightHand/pose?watchdog=1000")
    connected(source, server, "/RightHand/pose")
    pipeline = MotionPipeline(load_profile("ur3_t42", deep=False))
    runner = PipelineRunner(pipeline, source, realtime_priority=0)
    stream = Stream(server, "/RightHand/pose")
    runner.start()
    try:
        wait_until(lambda: pipeline.clutch.engaged, timeout=10)
        stream.flowing.clear()
        threading.Event().wait(0.3)
        stream.flowing.set()
        received = source.status().received
        wait_until(lambda: source.status().received > received + 5, timeout=10)
        assert pipeline.clutch.engaged and pipeline.counters.watchdog_trips == 0
        stream.flowing.clear()
        wait_until(lambda: pipeline.counters.watchdog_trips == 1, timeout=10)
        assert pipeline.clutch.released_by == "no valid sample for 1000 ms: engage again"
        stream.flowing.set()
        received = source.status().received
        wait_until(lambda: source.status().received > received + 10, timeout=10)
        assert not pipeline.clutch.engaged  # the safety rule: only a fresh engage binds again
    finally:
        stream.stop()
        runner.stop()
        pipeline.close()
