"""The conformance suite against the built-in pose sources of devices, each on what stands in
for its device here: a real UDP socket on loopback fed datagrams, a recording on disk, the
rosbridge stand-in on loopback, and the stand-ins of pyopenvr's and pyspacemouse's interfaces."""

from __future__ import annotations

import contextlib
import json
import socket
import tempfile
from pathlib import Path

import pytest

from telesim_gui.core.devices.ros import bridge
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.recording.channels import SAMPLE
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.testing import fake_openvr, fake_pyspacemouse
from telesim_gui.testing.conformance import PoseSourceConformance
from telesim_gui.testing.fake_pyspacemouse import FakeSpaceMouse
from telesim_gui.testing.rosbridge_server import RosbridgeServer


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class TestUdpTracker(PoseSourceConformance):
    BAD_SPECS = {"udp://127.0.0.1:70000": "port", "udp://10.1.2.3:9870": "loopback"}

    def stand_in(self):
        self.port = free_port()
        self.sent = 0
        return contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))

    def spec(self):
        return f"udp://127.0.0.1:{self.port}?id=right"

    def feed(self, source):
        self.sent += 1
        datagram = {"v": 1, "id": "right", "t": 0.01 * self.sent, "p": [0.3, 0.1, 0.2],
                    "q": [0.0, 0.0, 0.0, 1.0], "grip": 0.5, "engage": True, "valid": True, "frame": "robot"}
        with contextlib.suppress(OSError):
            self.device.sendto(json.dumps(datagram).encode(), ("127.0.0.1", self.port))

    def unreachable_spec(self):
        # The port is someone else's: listening on it fails at once.
        self._holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._holder.bind(("127.0.0.1", 0))
        self._stack.callback(self._holder.close)
        return f"udp://127.0.0.1:{self._holder.getsockname()[1]}"


@contextlib.contextmanager
def recording(seconds: float = 60.0, rate_hz: float = 20.0):
    """A session recording of a hand held still for `seconds`: long enough that the replay is
    still playing when a check looks."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "hand.mcap"
        with SessionRecorder(path) as recorder:
            for k in range(int(seconds * rate_hz)):
                t = k / rate_hz
                sample = PoseSample(t=t, position=[0.3, 0.0, 0.3], orientation=[1.0, 0.0, 0.0, 0.0],
                                    frame="robot", received=500.0 + t)
                recorder.record(SAMPLE, t, sample)
        yield path


class TestReplay(PoseSourceConformance):
    BAD_SPECS = {"replay:": "recording"}

    def stand_in(self):
        return recording()

    def spec(self):
        return f"replay:{self.device}"


@pytest.fixture(autouse=True)
def quick_bridge(monkeypatch):
    # The bridge gives up on a connect after seconds; here the stand-in answers or is not there.
    monkeypatch.setattr(bridge, "RECONNECT_INITIAL_S", 0.1)
    monkeypatch.setattr(bridge, "RECONNECT_MAX_S", 0.3)
    monkeypatch.setattr(bridge, "CONNECT_TIMEOUT_S", 0.5)


POSE = {"header": {"seq": 1, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": "world"},
        "pose": {"position": {"x": 0.31, "y": -0.12, "z": 0.25},
                 "orientation": {"x": 0.0, "y": 0.7071068, "z": 0.0, "w": 0.7071068}}}


class TestRosTopic(PoseSourceConformance):
    def stand_in(self):
        return RosbridgeServer()

    def spec(self):
        return f"ros://127.0.0.1:{self.device.port}/right/pose"

    def feed(self, source):
        self.device.publish("/right/pose", POSE)

    def unreachable_spec(self):
        return f"ros://127.0.0.1:{free_port(socket.SOCK_STREAM)}/right/pose"


class TestOpenVR(PoseSourceConformance):
    SPEC = "openvr:LHR-AAAA0001"
    FRAME = "steamvr"

    def stand_in(self):
        room = fake_openvr.FakeSteamVR()
        room.devices[3] = fake_openvr.FakeDevice("LHR-AAAA0001")
        return fake_openvr.installed(room)

    def unreachable_spec(self):
        self.device.init_error = fake_openvr.error_code.InitError_Init_NoServerForBackgroundApp(121, "")
        return self.SPEC


class TestSpaceMouse(PoseSourceConformance):
    SPEC = "spacemouse"
    BAD_SPECS = {"spacemouse?dead_band=2": "dead_band"}

    def stand_in(self):
        return fake_pyspacemouse.installed(FakeSpaceMouse())

    def unreachable_spec(self):
        self.device.plugged_in = False
        return self.SPEC
