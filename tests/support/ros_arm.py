"""A stand-in for a ROS robot arm (no ROS can run here) behind the rosbridge stand-in
(telesim_gui/testing/rosbridge_server.py): what a forward_position_controller and a
joint_state_broadcaster do, seen from rosbridge.

It takes the std_msgs/Float64MultiArray commands a client publishes on the command topic (read
from the bridge stand-in's record, each stamped with the time this arm first saw it), follows
the newest with a first-order lag as a servo loop would, and publishes sensor_msgs/JointState at
`rate_hz` to every subscriber. A test can make it lag more (`time_constant_s`), stop following
(`stuck`: a brake that did not release) or stop publishing (`quiet`). While the bridge is down
its joint states reach no one, as on ROS.

One thread, started by start() and ended by stop(); the attributes are plain values the test
sets from its own thread.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from telesim_gui.testing.rosbridge_server import RosbridgeServer

TICK_S = 0.005  # how often commands are looked for: their stamps are this exact


def joint_state(names, positions) -> dict:
    return {"header": {"stamp": {"secs": 0, "nsecs": 0}}, "name": list(names),
            "position": [float(p) for p in positions], "velocity": [], "effort": []}


class RosArm:
    def __init__(self, server: RosbridgeServer, joint_names, start, command_topic: str,
                 state_topic: str = "/joint_states", rate_hz: float = 100.0,
                 time_constant_s: float = 0.03) -> None:
        self.server, self.names = server, list(joint_names)
        self.command_topic, self.state_topic = command_topic, state_topic
        self.period = 1.0 / rate_hz
        self.time_constant_s = time_constant_s
        self.q = np.array(start, dtype=float)
        self.stuck = False
        self.quiet = False
        self.commands: list[tuple[float, np.ndarray]] = []  # (time first seen, q), oldest first
        self.published: list[float] = []  # time.monotonic() of every joint state sent
        self._target: np.ndarray | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ROS arm stand-in", daemon=True)

    def start(self) -> RosArm:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)

    def commands_since(self, t: float) -> list[np.ndarray]:
        return [q for seen, q in list(self.commands) if seen > t]

    @property
    def target(self) -> np.ndarray | None:
        """The newest command it took: where it comes to rest unless another comes."""
        return self._target

    def at_rest(self) -> bool:
        """Where its newest command (or, stuck, where it stopped) puts it."""
        target = self._target
        return self.stuck or target is None or bool(np.allclose(self.q, target, atol=1e-9, rtol=0.0))

    def _run(self) -> None:
        moved_at = published_at = time.monotonic()
        while not self._stop.wait(TICK_S):
            self._take_commands()
            now = time.monotonic()
            if self._target is not None and not self.stuck:
                alpha = 1.0 - np.exp(-(now - moved_at) / self.time_constant_s)
                self.q = self.q + alpha * (self._target - self.q)
            moved_at = now
            if not self.quiet and now - published_at >= self.period:
                published_at = now
                if self.server.publish(self.state_topic, joint_state(self.names, self.q)):
                    self.published.append(now)

    def _take_commands(self) -> None:
        msgs = self.server.messages(self.command_topic)
        if len(msgs) <= len(self.commands):
            return
        now = time.monotonic()
        for msg in msgs[len(self.commands):]:
            q = np.array(msg["data"], dtype=float)
            self.commands.append((now, q))
            self._target = q
