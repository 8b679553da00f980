"""The conformance suite against the built-in robot outputs and grippers of devices, each on what
stands in for its device here: the rosbridge stand-in and a UDP robot controller stand-in on
loopback, the stand-in of ur_rtde's interfaces, and the T42's Arduino on a pseudo-terminal."""

from __future__ import annotations

import socket
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest

from telesim_gui.core.devices.ros import bridge
from telesim_gui.core.devices.udp.udp_robot_standin import UdpRobotStandIn
from telesim_gui.testing import fake_ur_rtde
from telesim_gui.testing.arduino_t42 import ArduinoT42
from telesim_gui.testing.conformance import (
    GripperConformance,
    RobotOutputConformance,
    driver_context,
    wait_until,
)
from telesim_gui.testing.rosbridge_server import RosbridgeServer


@pytest.fixture(autouse=True)
def quick_bridge(monkeypatch):
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.1)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.3)
    monkeypatch.setattr(bridge, "CONNECT_TIMEOUT_S", 0.5)


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class TestRosController(RobotOutputConformance):
    BAD_SPECS = {"ros://127.0.0.1:9090?rate=-5": "rate", "ros://127.0.0.1:9090?rate=0": "rate"}

    def stand_in(self):
        return RosbridgeServer()

    def spec(self):
        return f"ros://127.0.0.1:{self.device.port}"

    def unreachable_spec(self):
        return f"ros://127.0.0.1:{free_tcp_port()}"


class TestUrRtde(RobotOutputConformance):
    SPEC = "ur-rtde://10.0.0.5"
    BAD_SPECS = {"ur-rtde:": "address", "ur-rtde://10.0.0.5?gain=5": "gain"}

    def stand_in(self):
        return fake_ur_rtde.installed(fake_ur_rtde.FakeUrController(driver_context().profile.arm.home))

    def unreachable_spec(self):
        self.device.refuse_with = "connect: Connection refused"
        return self.SPEC


class TestUdpRobot(RobotOutputConformance):
    BAD_SPECS = {"udp-robot:": "address"}

    def stand_in(self):
        return UdpRobotStandIn(driver_context().profile.arm.home)

    def spec(self):
        host, port = self.device.address
        return f"udp-robot://{host}:{port}"

    def settle(self, output):
        # It sends nothing until the controller has answered with its joints.
        wait_until(lambda: output.reported_state() is not None, self.WAIT_S)


@contextmanager
def arduino():
    with tempfile.TemporaryDirectory() as folder:
        board = ArduinoT42(Path(folder)).plug()
        try:
            yield board
        finally:
            board.unplug()


class TestT42(GripperConformance):
    BAD_SPECS = {"t42:auto?vid=xyz": "vid"}

    def stand_in(self):
        return arduino()

    def spec(self):
        return f"t42:{self.device.path}"

    def unreachable_spec(self):
        return f"t42:{self.device.path.parent / 'no-such-port'}"


class TestBaxterGripper(GripperConformance):
    REPORTS_POSITION = False  # no arm behind the rosbridge stand-in publishes the gripper's state
    def stand_in(self):
        return RosbridgeServer()

    def spec(self):
        return f"ros://127.0.0.1:{self.device.port}"

    def context(self):
        return driver_context("baxter")

    def unreachable_spec(self):
        return f"ros://127.0.0.1:{free_tcp_port()}"
