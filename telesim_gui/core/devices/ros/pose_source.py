"""A hand pose from ROS through rosbridge: geometry_msgs/PoseStamped (or Pose), with the grip
from a std_msgs/Bool trigger or a 0…1 closure (SenseGlove's thumb–index distance, Float32/64).

TELESIM's own publisher (vr_publisher's vr_publish.py) sends a bare geometry_msgs/Pose on
`RightHand/pose`, in SteamVR's axes relative to the headset, at 20 Hz, and std_msgs/Bool on
`RightHand/trigger`: `ros://HOST:9090?preset=telesim` takes it as it is (PRESETS below).

Each pose message becomes one sample carrying the newest grip and engage; a grip or trigger
message alone produces no sample (re-sending an old pose under a new time would hide a tracker
that stopped). Without an engage topic the source is engaged: the window's engage gate is the
deliberate act.

type=auto (the default) subscribes without a type: rosbridge then infers it from the topic's
publisher, so a Pose and a PoseStamped publisher both work (a typed subscription that differs
from the publisher's type is refused by rosbridge). Inference works only once a publisher exists
— so the subscription is repeated until the first pose arrives, and rosbridge's complaint
("cannot infer topic type") shows in status().last_error meanwhile. A bare geometry_msgs/Pose
is read as well as a PoseStamped, whatever the type asked for.

What is wrong shows in status().last_error: an unreachable bridge, a refused subscription
(rosbridge's own words), or no pose NO_POSE_S after connecting; `never_connected` says it
for a headless run that must exit when nothing ever came.

The pipeline's watchdog holds the arm after `watchdog_ms` without a pose (PoseSource.watchdog_s):
rosbridge, JSON over a websocket, stalls 130–140 ms under load, and TELESIM's publisher sends
every 50 ms, so a network source gets WATCHDOG_MS, not the pipeline's 100 ms.
"""

from __future__ import annotations

import time

from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.ros import messages
from telesim_gui.core.devices.ros.bridge import DEFAULT_PORT
from telesim_gui.core.devices.ros.link import BridgeLink, open_link
from telesim_gui.core.messages.sample import PoseSample

INSTALL_HINT = "pip install 'telesim-gui[ros]'"
AUTO_RETRY_S = 2.0  # type=auto: how often to ask rosbridge again until the first pose arrives
NO_POSE_S = 5.0  # connected this long without a pose: status says the topic is silent
WATCHDOG_MS = 300.0  # the default hold after silence for a pose that comes through rosbridge
# preset=telesim: TELESIM's vr_publish.py as it is. A preset fills only what is left at its default.
PRESETS = {"telesim": {"topic": "/RightHand/pose", "trigger": "/RightHand/trigger",
                       "msg_type": "auto", "frame": "steamvr"}}


class RosPoseSource(PoseSource):
    SCHEME, TITLE = "ros", "ROS topic (rosbridge)"
    REQUIRES = ("roslibpy",)
    INSTALL_HINT = INSTALL_HINT
    PARAMS = (
        Param("host", default="localhost", where="host", help="rosbridge host"),
        Param("port", int, DEFAULT_PORT, where="port", help="rosbridge websocket port"),
        Param("topic", default="/right/pose", where="path", help="the pose topic"),
        Param("trigger", default=None, help="std_msgs/Bool topic: pressed closes the gripper"),
        Param("grip", default=None, help="std_msgs/Float32|Float64 topic, 0 open … 1 closed"),
        Param("grip_type", default="Float32", choices=("Float32", "Float64"),
              help="the grip topic's type"),
        Param("engage", default=None, help="std_msgs/Bool topic for the clutch (none: engaged)"),
        Param("msg_type", default="auto", key="type", choices=("auto", "Pose", "PoseStamped"),
              help="the pose topic's type; auto lets rosbridge infer it from its publisher"),
        Param("frame", default="robot", choices=("robot", "steamvr"),
              help="the frame the poses are in"),
        Param("watchdog_ms", float, WATCHDOG_MS, key="watchdog",
              help="hold the arm after this many ms without a pose"),
        Param("preset", default=None, choices=tuple(PRESETS),
              help="telesim: TELESIM's vr_publish.py (RightHand/pose, its trigger, SteamVR frame)"),
    )

    def __init__(self, host: str = "localhost", port: int = DEFAULT_PORT, topic: str = "/right/pose",
                 trigger: str | None = None, grip: str | None = None, grip_type: str = "Float32",
                 engage: str | None = None, msg_type: str = "auto",
                 frame: str = "robot", watchdog_ms: float = WATCHDOG_MS, preset: str | None = None) -> None:
        if not watchdog_ms > 0:
            raise ValueError(f"watchdog: {watchdog_ms!r} must be positive (ms)")
        if preset is not None:
            if preset not in PRESETS:
                raise ValueError(f"preset: {preset!r} is not one of {', '.join(PRESETS)}")
            given = {"topic": topic, "trigger": trigger, "msg_type": msg_type, "frame": frame}
            defaults = {p.name: p.default for p in self.PARAMS}
            given.update({k: v for k, v in PRESETS[preset].items() if given[k] == defaults[k]})
            topic, trigger, msg_type, frame = (given[k] for k in ("topic", "trigger", "msg_type", "frame"))
        self.preset, self.watchdog_ms = preset, float(watchdog_ms)
        self.watchdog_s = self.watchdog_ms / 1000.0
        self.host, self.port = host, port
        self.topic = topic if topic.startswith("/") else "/" + topic
        self.trigger, self.grip, self.grip_type, self.engage = trigger, grip, grip_type, engage
        self.msg_type, self.frame = msg_type, frame
        shown = f"[{host}]" if ":" in host else host
        super().__init__(f"ros://{shown}:{port}{self.topic}")
        self._link: BridgeLink | None = None
        self._grip_value = 0.0
        self._engaged = engage is None
        self._silent: str | None = None  # connected, yet no pose came: what status says

    def configure(self, **values) -> None:
        before = self.watchdog_ms
        super().configure(**values)
        if not self.watchdog_ms > 0:
            self.watchdog_ms = before
            raise ValueError(f"watchdog: {values.get('watchdog_ms')!r} must be positive (ms)")
        self.watchdog_s = self.watchdog_ms / 1000.0

    @property
    def never_connected(self) -> str | None:
        """Why no pose has come since connect(), once that is worth saying (the bridge's connect
        timeout, a refusal, NO_POSE_S of silence); None once a pose came or while it may still."""
        link = self._link
        if link is None or self.status().received:
            return None
        refused = link.refused.get(self.topic)
        return link.never_connected() or (refused and _with_hint(refused)) or self._silent

    def connect(self) -> None:
        if self._link is not None:
            return
        self._reset()
        self._grip_value, self._engaged, self._silent = 0.0, self.engage is None, None
        link = open_link(self, self.host, self.port, self._on_bridge)
        pose_type = None if self.msg_type == "auto" else messages.POSE_TYPES[self.msg_type]
        link.subscribe(self.topic, pose_type, self._on_pose)
        if self.trigger:
            link.subscribe(self.trigger, messages.BOOL, self._on_trigger)
        if self.grip:
            grip_type = messages.FLOAT64 if self.grip_type == "Float64" else messages.FLOAT32
            link.subscribe(self.grip, grip_type, self._on_grip)
        if self.engage:
            link.subscribe(self.engage, messages.BOOL, self._on_engage)
        if pose_type is None:
            self._retry_untyped(link)

    def _retry_untyped(self, link: BridgeLink) -> None:
        # rosbridge infers a type only from a publisher it already knows; until the first pose
        # arrives, ask again now and then (the tracker's node may start after us).
        bridge = link.bridge
        if self._link is not link or bridge is None or self.status().received:
            return
        bridge.resubscribe(self.topic)
        bridge.call_later(AUTO_RETRY_S, lambda: self._retry_untyped(link))

    def close(self) -> None:
        link, self._link = self._link, None
        if link is not None:
            link.close()
        with self._lock:
            failed = self._state == "error" and link is None
        if not failed:
            self._set_state("disconnected")

    # --- on the bridge's thread ---

    def _on_bridge(self, state: str, message: str | None) -> None:
        link = self._link
        if link is None:
            return  # a late word from a bridge this source has let go of
        if state == "connected":
            self._set_state("connected")
            if link.bridge is not None and not self.status().received:
                link.bridge.call_later(NO_POSE_S, lambda: self._check_silence(link))
        elif state == "error":
            self._set_state("error", message)
        elif state == "refused" and message and link.refused.get(self.topic) == message:
            self._note_error(_with_hint(message))
        elif message:
            self._note_error(message)

    def _check_silence(self, link: BridgeLink) -> None:
        if self._link is not link or self.status().received or self.status().state != "connected":
            return
        self._silent = (f"no pose on {self.topic} in {NO_POSE_S:g} s since connecting to rosbridge "
                        f"at {link.bridge.address if link.bridge else self.host}: is its publisher "
                        f"running, and is that its topic?")
        refused = link.refused.get(self.topic)
        self._note_error(_with_hint(refused) if refused else self._silent)

    def _on_pose(self, msg) -> None:
        received = time.monotonic()
        reading = messages.read_pose(msg)
        if isinstance(reading, str):
            self._drop(reading)
            return
        self._publish(PoseSample(
            t=reading.stamp if reading.stamp is not None else received,
            position=reading.position,
            orientation=reading.orientation,
            grip=self._grip_value,
            engage=self._engaged,
            valid=True,
            frame=self.frame,  # type: ignore[arg-type]  # a declared choice
            received=received,
        ))

    def _on_trigger(self, msg) -> None:
        pressed = messages.read_bool(msg)
        if isinstance(pressed, str):
            self._drop(f"trigger_{pressed}")
        else:
            self._grip_value = 1.0 if pressed else 0.0

    def _on_grip(self, msg) -> None:
        closure = messages.read_fraction(msg)
        if isinstance(closure, str):
            self._drop(f"grip_{closure}")
        else:
            self._grip_value = closure

    def _on_engage(self, msg) -> None:
        engaged = messages.read_bool(msg)
        if isinstance(engaged, str):
            self._drop(f"engage_{engaged}")
        else:
            self._engaged = engaged


def _with_hint(refusal: str) -> str:
    if "already established" not in refusal:
        return refusal
    return f"{refusal} (type=auto takes whatever type the publisher sends)"
