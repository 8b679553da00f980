"""Baxter's electric gripper through rosbridge: baxter_core_msgs/EndEffectorCommand out,
EndEffectorState back, on the profile's outputs.ros gripper topics.

Directions: the profile's command runs from command_min = open to command_max = closed (as the
grip does, 0 open … 1 closed), while Baxter's "go" position runs from 100 = open to 0 = closed;
the state's position is read back the same way. The profile's speed and force settings go in a
"configure" command on every connect and whenever the force limit changes; the holding force
never exceeds the force limit (the limit is what an output must not close harder than).

"go" is sent from this driver's thread, only when the position moved more than MIN_STEP_PCT or
at most every REFRESH_S for smaller changes, and never faster than MIN_INTERVAL_S — the pipeline
sends 500 commands a second and rosbridge must not be flooded with them.
"""

from __future__ import annotations

import time

from telesim_gui.core.config.gripper import Gripper
from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.gripper_output import GripperOutput
from telesim_gui.core.devices.ros import messages
from telesim_gui.core.devices.ros.bridge import DEFAULT_PORT
from telesim_gui.core.devices.ros.link import BridgeLink, Worker, close_link, open_link
from telesim_gui.core.devices.ros.pose_source import INSTALL_HINT
from telesim_gui.core.messages.command import GripperCommand

MIN_STEP_PCT = 0.5  # of Baxter's 0…100 stroke
REFRESH_S = 0.1
MIN_INTERVAL_S = 0.02
STALE_S = 0.5
# baxter_interface's own defaults, for a profile that leaves a setting out.
DEFAULTS = {"velocity": 50.0, "holding_force": 30.0, "dead_zone": 5.0}


class BaxterRosGripper(GripperOutput):
    SCHEME, TITLE = "ros", "Baxter electric gripper (rosbridge)"
    REQUIRES = ("roslibpy",)
    INSTALL_HINT = INSTALL_HINT
    PARAMS = (
        Param("host", default="localhost", where="host", help="rosbridge host"),
        Param("port", int, DEFAULT_PORT, where="port", help="rosbridge websocket port"),
    )

    @classmethod
    def create(cls, values, context):
        if context.profile.gripper.kind != "baxter_electric":
            # Its commands are Baxter's: sent to another robot's gripper they would mean nothing.
            raise ValueError(f"ros: Baxter's electric gripper, but this profile's gripper is "
                             f"'{context.profile.gripper.kind}' (use t42:PORT or sim)")
        ros = context.profile.outputs.ros
        return cls(context.profile.gripper, values.get("host") or "localhost",
                   values.get("port") or DEFAULT_PORT, ros.gripper_command_topic,
                   ros.gripper_state_topic)

    def __init__(self, gripper: Gripper, host: str = "localhost", port: int = DEFAULT_PORT,
                 command_topic: str = "/robot/end_effector/right_gripper/command",
                 state_topic: str = "/robot/end_effector/right_gripper/state") -> None:
        shown = f"[{host}]" if ":" in host else host
        super().__init__(f"ros://{shown}:{port} {command_topic}")
        self.gripper, self.host, self.port = gripper, host, port
        self.command_topic, self.state_topic = command_topic, state_topic
        self._link: BridgeLink | None = None
        self._pending: GripperCommand | None = None
        self._reading: tuple[float, float, float] | None = None  # position %, force %, monotonic
        self._hardware_id = messages.ELECTRIC_GRIPPER_ID
        self._sequence = 0
        self._sent_go: tuple[float, float] | None = None  # (Baxter position, monotonic time)
        self._sent_force: float | None = None  # the force limit the last configure carried
        self._force = gripper.force_limit_pct
        self._ever_connected = False
        self._worker = Worker()

    # --- units ---

    def to_baxter(self, position: float) -> float:
        """Command units (command_min open … command_max closed) → Baxter's 100 open … 0 closed."""
        g = self.gripper
        closed = (position - g.command_min) / (g.command_max - g.command_min)
        return min(max(100.0 * (1.0 - closed), 0.0), 100.0)

    def from_baxter(self, percent: float) -> float:
        g = self.gripper
        return g.command_min + (1.0 - percent / 100.0) * (g.command_max - g.command_min)

    # --- the link ---

    def connect(self) -> None:
        if self._link is not None:
            return
        self._pending, self._reading, self._sent_go, self._sent_force = None, None, None, None
        self._ever_connected = False
        link = open_link(self, self.host, self.port, self._on_bridge)
        link.advertise(self.command_topic, messages.END_EFFECTOR_COMMAND)
        link.subscribe(self.state_topic, messages.END_EFFECTOR_STATE, self._on_state_msg)
        self._worker.start(self._run, f"gripper {self.name}")

    def close(self) -> None:
        self._worker.stop()
        close_link(self)
        self._reading = None
        self._set_state("disconnected")

    @property
    def never_connected(self) -> str | None:
        """Why this has not worked since connect(): the bridge never answered (after its connect
        timeout) or rosbridge refused one of its topics; None otherwise."""
        return None if self._link is None else self._link.first_failure()

    def _on_bridge(self, state: str, message: str | None) -> None:
        if self._link is None:
            return
        if state == "connected":
            if self._ever_connected:
                self._count("reconnects")
            self._ever_connected = True
            self._sent_force, self._sent_go = None, None  # configure again: it may have rebooted
            with self._lock:
                self._state = "stopped" if self._state == "stopped" else "connected"
            self._worker.wake.set()
        elif state == "error":
            with self._lock:
                stopped = self._state == "stopped"
            if not stopped:  # an E-stop outlives an outage
                self._set_state("error", message)
            else:
                with self._lock:
                    self._last_error = message
        elif message:
            with self._lock:
                self._last_error = message

    # --- commands ---

    def _deliver(self, command: GripperCommand, t: float) -> None:
        self._pending = command
        self._worker.wake.set()

    def _run(self) -> None:
        while not self._worker.stopping.is_set():
            self._worker.wake.wait(REFRESH_S)
            self._worker.wake.clear()
            if self._state != "connected" or self._worker.stopping.is_set():
                continue
            if self._sent_force is None or self._force != self._sent_force:
                self._configure(self._force)
            command = self._pending
            if command is None:
                continue
            if command.force_limit_pct != self._sent_force:
                self._force = command.force_limit_pct
                self._configure(self._force)
            if self._go(self.to_baxter(command.position)):
                self._worker.stopping.wait(MIN_INTERVAL_S)

    def _configure(self, force_limit_pct: float) -> None:
        g = self.gripper
        force = min(max(float(force_limit_pct), 0.0), 100.0)
        holding = g.holding_force_pct if g.holding_force_pct is not None else DEFAULTS["holding_force"]
        args = {"velocity": g.velocity_pct if g.velocity_pct is not None else DEFAULTS["velocity"],
                "moving_force": force,
                "holding_force": min(holding, force),
                "dead_zone": g.dead_zone_pct if g.dead_zone_pct is not None else DEFAULTS["dead_zone"]}
        if self._command("configure", args):
            self._sent_force = force_limit_pct

    def _go(self, percent: float) -> bool:
        now = time.monotonic()
        sent = self._sent_go
        if sent is not None:
            moved = abs(percent - sent[0])
            if moved == 0.0 or (moved <= MIN_STEP_PCT and now - sent[1] < REFRESH_S):
                return False
        if self._command("go", {"position": round(percent, 3)}):
            self._sent_go = (percent, now)
            return True
        return False

    def _command(self, command: str, args: dict | None) -> bool:
        link = self._link
        self._sequence += 1
        msg = messages.end_effector_command(command, args, self._sequence,
                                            hardware_id=self._hardware_id)
        sent = link is not None and link.publish(self.command_topic, msg)
        self._count(command if sent else "not_sent")
        return sent

    def _halt(self) -> None:
        self._pending = None
        self._command("stop", None)  # the fingers stop where they are

    # --- state ---

    def _on_state_msg(self, msg) -> None:
        reading = messages.read_end_effector_state(msg)
        if isinstance(reading, str):
            self._count(f"state_{reading}")
            return
        hardware_id = msg.get("id")
        if isinstance(hardware_id, int) and not isinstance(hardware_id, bool) and hardware_id > 0:
            self._hardware_id = hardware_id  # as baxter_interface: command the gripper it reports
        if msg.get("calibrated") == 0 or msg.get("error") == 1:
            with self._lock:
                self._last_error = ("Baxter's gripper reports an error" if msg.get("error") == 1
                                    else "Baxter's gripper is not calibrated")
        self._reading = (reading[0], reading[1], time.monotonic())

    def position_and_load(self) -> tuple[float | None, float | None]:
        reading = self._reading
        if reading is None or self._state == "disconnected" or time.monotonic() - reading[2] > STALE_S:
            return None, None
        return self.from_baxter(reading[0]), min(max(reading[1], 0.0), 100.0)
