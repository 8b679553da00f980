"""Joint commands to a ROS robot through rosbridge, for ROS 2 and ROS 1 alike:

- forward_position: std_msgs/Float64MultiArray to a ROS 2 forward_position_controller, as
  TELESIM drove its UR3;
- joint_trajectory: trajectory_msgs/JointTrajectory, one point, the profile's joint names,
  reached profile.outputs.ros.trajectory_time_s after it arrives;
- baxter_joint_command: baxter_core_msgs/JointCommand in POSITION_MODE (Baxter, ROS 1).

If this program dies, what stops the arm is the robot's side. Baxter's motor control loop times
out when no JointCommand came for its command timeout (0.2 s by default; another program may
have raised it or turned it off) and holds the joints where they are, so this output sets it to
BAXTER_COMMAND_TIMEOUT_S on its limb's joint_command_timeout on every connection, and again each
second (rosbridge does not latch it for us). forward_position and joint_trajectory controllers
hold the last position they were given: the arm goes no further than that (a trajectory's one
point is trajectory_time_s ahead) and then stands.

The pipeline releases commands at 500 Hz; JSON over a websocket cannot carry that well, so
send() only leaves the newest command for this output's thread, which publishes at most
`rate_hz` (latest wins). sensor_msgs/JointState is read back, by name, for reported_joints().
The E-stop publishes one hold — where the robot says it is, else the last command — and nothing
more until resume().
"""

from __future__ import annotations

import threading
import time

import numpy as np

from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.robot_output import RobotOutput
from telesim_gui.core.devices.ros import messages
from telesim_gui.core.devices.ros.bridge import DEFAULT_PORT
from telesim_gui.core.devices.ros.link import BridgeLink, Worker, close_link, open_link
from telesim_gui.core.devices.ros.pose_source import INSTALL_HINT
from telesim_gui.core.messages.command import JointCommand

CONTROLLERS = ("forward_position", "joint_trajectory", "baxter_joint_command")
COMMAND_TYPES = {"forward_position": messages.FLOAT64_MULTI_ARRAY,
                 "joint_trajectory": messages.JOINT_TRAJECTORY,
                 "baxter_joint_command": messages.BAXTER_JOINT_COMMAND}
STALE_S = 0.5  # joint states older than this are not where the robot is now
BAXTER_COMMAND_TIMEOUT_S = 0.2  # Baxter's own default: it holds 0.2 s after the last command
COMMAND_TIMEOUT_EVERY_S = 1.0  # said again this often, for a subscriber that connected late
FLOAT64 = "std_msgs/Float64"


class RosRobotOutput(RobotOutput):
    SCHEME, TITLE = "ros", "ROS controller (rosbridge)"
    REQUIRES = ("roslibpy",)
    INSTALL_HINT = INSTALL_HINT
    PARAMS = (
        Param("host", default="localhost", where="host", help="rosbridge host"),
        Param("port", int, DEFAULT_PORT, where="port", help="rosbridge websocket port"),
        Param("controller", default=None, choices=CONTROLLERS,
              help="the command message (default: the profile's outputs.ros.controller)"),
        Param("topic", default=None, help="command topic (default: the profile's)"),
        Param("states", default=None, help="sensor_msgs/JointState topic (default: the profile's)"),
        Param("rate_hz", float, 100.0, key="rate", help="most commands published a second"),
    )

    @classmethod
    def create(cls, values, context):
        ros = context.profile.outputs.ros
        return cls(host=values.get("host") or "localhost",
                   port=values.get("port") or DEFAULT_PORT,
                   joint_names=context.profile.arm.joint_names,
                   controller=values.get("controller") or ros.controller,
                   topic=values.get("topic") or ros.command_topic,
                   states=values.get("states") or ros.joint_state_topic,
                   rate_hz=values.get("rate_hz", 100.0),  # 0 is refused, not taken for the default
                   trajectory_time_s=ros.trajectory_time_s)

    def __init__(self, host: str, port: int, joint_names, controller: str = "forward_position",
                 topic: str = "/forward_position_controller/commands", states: str = "/joint_states",
                 rate_hz: float = 100.0, trajectory_time_s: float = 0.05) -> None:
        if controller not in CONTROLLERS:
            raise ValueError(f"controller: {controller!r} is not one of {', '.join(CONTROLLERS)}")
        if not rate_hz > 0:
            raise ValueError(f"rate: {rate_hz!r} must be positive")
        shown = f"[{host}]" if ":" in host else host
        super().__init__(f"ros://{shown}:{port} {controller} on {topic}")
        self.host, self.port, self.controller = host, port, controller
        self.topic, self.states, self.rate_hz = topic, states, float(rate_hz)
        self.joint_names = list(joint_names)
        # What configure(controller=None, …) falls back to at the next connect().
        self._defaults = {"controller": controller, "topic": topic, "states": states, "rate_hz": rate_hz}
        self._ever_connected = False
        self.trajectory_time_s = float(trajectory_time_s)
        self._link: BridgeLink | None = None
        self._pending: JointCommand | None = None  # the newest command not yet published
        self._last_q: np.ndarray | None = None  # the last published position
        self._joints: dict[str, tuple[float, float]] = {}  # name -> (position, monotonic time)
        self._halted = False  # E-stopped: nothing is published until resume()
        self._publish_lock = threading.Lock()  # keeps the hold after any command in flight
        self._worker = Worker()
        self._timeout_said_at = -np.inf  # when the robot was last told its command timeout

    # --- the link ---

    def connect(self) -> None:
        if self._link is not None:
            return
        for name, default in self._defaults.items():
            if getattr(self, name) is None:
                setattr(self, name, default)
        self._halted, self._pending, self._joints, self._ever_connected = False, None, {}, False
        link = open_link(self, self.host, self.port, self._on_bridge)
        link.advertise(self.topic, COMMAND_TYPES[self.controller])
        link.subscribe(self.states, messages.JOINT_STATE, self._on_joint_state)
        if self.controller == "baxter_joint_command":
            link.advertise(self._timeout_topic, FLOAT64)
        self._worker.start(self._run, f"output {self.name}")

    def close(self) -> None:
        self._worker.stop()
        close_link(self)
        self._joints = {}
        self._set_state("disconnected")

    @property
    def never_connected(self) -> str | None:
        """Why this has not worked since connect(): the bridge never answered (after its connect
        timeout) or rosbridge refused one of its topics; None otherwise."""
        return None if self._link is None else self._link.first_failure()

    def stop(self) -> None:
        # Remembered even while the bridge is down: it must not come back to a moving robot.
        self._halted = True
        super().stop()

    def resume(self) -> None:
        self._pending = None  # a command from before the stop is not what to do now
        super().resume()
        with self._lock:
            if self._state == "connected":
                self._halted = False

    def _on_bridge(self, state: str, message: str | None) -> None:
        if self._link is None:
            return
        if state == "connected":
            self._timeout_said_at = -np.inf  # a robot that restarted is told again at once
            if self._ever_connected:
                self._count("reconnects")
            self._ever_connected = True
            self._set_state("stopped" if self._halted else "connected")
        elif state == "error":
            self._set_state("error", message)
        elif message:
            with self._lock:
                self._last_error = message

    # --- commands ---

    def _deliver(self, command: JointCommand) -> None:
        self._pending = command  # latest wins
        self._worker.wake.set()

    def _run(self) -> None:
        period = 1.0 / self.rate_hz if self.rate_hz > 0 else 0.01
        done = None  # the last command taken; never clearing `_pending` loses none sent meanwhile
        while not self._worker.stopping.is_set():
            self._worker.wake.wait(0.1)
            self._worker.wake.clear()
            self._say_command_timeout()
            command = self._pending
            if command is None or command is done:
                continue
            done = command
            with self._publish_lock:
                if self._state == "connected" and not self._halted:
                    self._publish(command.q)
            self._worker.stopping.wait(period)  # the rate limit; newer commands replace `_pending`

    @property
    def _timeout_topic(self) -> str:
        """Baxter's command timeout, beside its joint_command: /robot/limb/<side>/joint_command_timeout."""
        return f"{self.topic.rsplit('/', 1)[0]}/joint_command_timeout"

    def _say_command_timeout(self) -> None:
        if self.controller != "baxter_joint_command" or self._state not in ("connected", "stopped"):
            return
        now = time.monotonic()
        if now - self._timeout_said_at < COMMAND_TIMEOUT_EVERY_S:
            return
        link = self._link
        if link is not None and link.publish(self._timeout_topic, {"data": BAXTER_COMMAND_TIMEOUT_S}):
            self._timeout_said_at = now

    def _halt(self) -> None:
        self._halted = True
        self._pending = None
        hold = self.reported_joints()
        if hold is None:
            hold = self._last_q
        if hold is None:
            return  # nothing was sent: the robot is where it was
        with self._publish_lock:
            self._publish(hold)
        self._count("halts")

    def _publish(self, q) -> None:
        q = np.asarray(q, dtype=float)
        if len(q) != len(self.joint_names) or not np.all(np.isfinite(q)):
            self._count("bad_commands")
            return
        if self.controller == "forward_position":
            msg = messages.float64_multi_array(q)
        elif self.controller == "joint_trajectory":
            msg = messages.joint_trajectory(self.joint_names, q, self.trajectory_time_s)
        else:
            msg = messages.baxter_joint_command(self.joint_names, q)
        link = self._link
        if link is not None and link.publish(self.topic, msg):
            self._last_q = q
            self._count("published")
        else:
            self._count("not_sent")

    # --- joint states ---

    def _on_joint_state(self, msg) -> None:
        positions = messages.read_joint_state(msg)
        if isinstance(positions, str):
            self._count(f"joint_state_{positions}")
            return
        now = time.monotonic()
        # Merged by name, so a publisher that splits the joints over several messages (the arm
        # in one, a gripper in another) still reports the whole arm. Rebound, never mutated:
        # reported_joints() reads it from the pipeline's thread without a lock.
        joints = dict(self._joints)
        joints.update({name: (p, now) for name, p in positions.items() if name in self.joint_names})
        self._joints = joints

    def reported_joints(self) -> np.ndarray | None:
        state = self.reported_state()
        return None if state is None else state[0]

    def reported_state(self) -> tuple[np.ndarray, float] | None:
        """The joints and when the oldest of them arrived (a joint not heard of counts as stale)."""
        joints = self._joints
        oldest = time.monotonic() - STALE_S
        values, measured = [], np.inf
        for name in self.joint_names:
            entry = joints.get(name)
            if entry is None or entry[1] < oldest:
                return None
            values.append(entry[0])
            measured = min(measured, entry[1])
        return np.array(values), float(measured)
