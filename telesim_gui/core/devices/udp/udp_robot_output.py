"""A robot that takes a stream of joint targets over UDP, one JSON object per datagram
(`udp-robot://HOST:PORT`): a generic link for a robot controller of one's own (a micro-controller,
a vendor bridge, a simulator on another machine), documented in docs/udp-robot.md.

From this output's own socket (an ephemeral port) to HOST:PORT, UTF-8 JSON:

    {"type": "command", "seq": 17, "t_sent": 1234.5678, "q": [0.1, -1.2, …], "engaged": true}
        every command the pipeline releases (500 Hz), `q` in radians in the profile's joint order;
        `seq` counts up from 1 per connect(); `t_sent` is this machine's time.monotonic() (s)
    {"type": "stop", "t_sent": 1234.5679}
        a protective stop: hold where you are, at once. Sent by the E-stop the moment it trips
        (from any thread, not queued behind commands), repeated every STOP_REPEAT_S while stopped
        (a datagram can be lost) and once by close()
    {"type": "hello", "t_sent": 1234.5}
        "here I am": every HELLO_EVERY_S until joint states arrive, so the robot learns where to
        send them (a real robot gets no command before it has said where it is)

Back to the same socket, from the robot:

    {"type": "joints", "t": 98.76, "q": [0.1, -1.2, …]}
        where the arm is; `t` is the robot's own clock (only its order matters: a datagram older
        than the last one is dropped). Anything else is counted by reason in status().counts
        and otherwise ignored.

The socket is connect()ed to HOST:PORT, so the kernel drops datagrams from anyone else. Safety:
no command is put on the wire after a stop datagram until resume() and then a disengaged
command (the arm is never sent a target it was not following), and send() never blocks the
pipeline — a non-blocking send, whose failures are counted.
"""

from __future__ import annotations

import json
import socket
import threading
import time

import numpy as np

from telesim_gui.core.devices.driver import DriverContext, Param
from telesim_gui.core.devices.robot_output import JointsWithArrival, RobotOutput
from telesim_gui.core.devices.udp.socket_thread import SocketThread
from telesim_gui.core.messages.command import JointCommand

DEFAULT_PORT = 9880
MAX_DATAGRAM = 4096  # bytes from the robot; larger ones are dropped as "too_large"
JOINTS_STALE_S = 0.5  # joint states older than this are not where the robot is now
HELLO_EVERY_S = 0.2
STOP_REPEAT_S = 0.1
_POLL_S = 0.05  # the receiver's wake-up: hellos and repeated stops are sent on this beat
_RECV_BUFFER = 65536  # > MAX_DATAGRAM, so an oversized datagram is seen whole

JOINT_DROPS = ("too_large", "not_utf8", "not_json", "not_object", "unknown_type", "missing_field",
               "wrong_type", "wrong_length", "non_finite", "out_of_order")


def _reject_constant(name: str):
    raise ValueError(f"{name} is not JSON")  # Python's json would accept NaN and Infinity


def parse_joints(data: bytes, n_joints: int) -> tuple[float, np.ndarray] | str:
    """A datagram from the robot -> (its time, its joints), or the reason it is dropped (one of
    JOINT_DROPS but "out_of_order", which needs the previous one). Never raises: anything can
    arrive on a UDP port."""
    if len(data) > MAX_DATAGRAM:
        return "too_large"
    try:
        obj = json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except UnicodeDecodeError:
        return "not_utf8"
    except (ValueError, RecursionError):
        return "not_json"
    if not isinstance(obj, dict):
        return "not_object"
    if obj.get("type") != "joints":
        return "unknown_type"
    if "t" not in obj or "q" not in obj:
        return "missing_field"
    t, q = obj["t"], obj["q"]
    if not _is_number(t) or not isinstance(q, list) or not all(_is_number(v) for v in q):
        return "wrong_type"
    if len(q) != n_joints:
        return "wrong_length"
    try:
        values = np.array([float(t), *q], dtype=float)
    except OverflowError:  # an integer literal too large for a double
        return "non_finite"
    if not np.all(np.isfinite(values)):
        return "non_finite"
    return float(values[0]), values[1:]


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def encode(message: dict) -> bytes:
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()


class UdpRobotOutput(JointsWithArrival, RobotOutput):
    SCHEME, TITLE = "udp-robot", "Robot over UDP (JSON joint stream)"
    PARAMS = (
        Param("host", where="host", help="the robot controller's address"),
        Param("port", int, DEFAULT_PORT, where="port", help="the robot controller's UDP port"),
    )

    @classmethod
    def create(cls, values, context: DriverContext):
        return cls(values["host"], values["port"], n_joints=context.profile.dof)

    def __init__(self, host: str, port: int = DEFAULT_PORT, n_joints: int = 6):
        if not host:
            raise ValueError("udp-robot: give the robot's address, e.g. udp-robot://192.168.1.20:9880")
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise ValueError(f"udp-robot: the port must be 1…65535, not {port!r}")
        shown = f"[{host}]" if ":" in host else host
        super().__init__(f"udp-robot://{shown}:{port}")
        self.host, self.port, self.n_joints = host, port, n_joints
        # Held while a datagram is put on the wire: a command that saw the link connected is out
        # before the stop datagram, or not at all — never after it.
        self._wire = threading.Lock()
        self._link = SocketThread()  # the socket and the thread that reads it
        self._closing = self._link.stopping
        self._seq = 0
        self._rearm = False  # after a stop: no engaged command until a disengaged one went out
        self._joints: tuple[float, np.ndarray, float] | None = None  # (robot t, q, monotonic read)
        self._stop_sent_at = 0.0

    # --- the interface ---

    @property
    def local_address(self) -> tuple[str, int] | None:
        """Where this output sends from, which the robot's joint states come back to; None if closed."""
        sock = self._link.sock
        return None if sock is None else sock.getsockname()[:2]

    def connect(self) -> None:
        """Open the socket towards the robot and start the receiver; OSError (and status
        "error" saying why) if the address cannot be resolved or the socket not opened."""
        if self._link.running:
            return
        try:
            family, _, _, _, address = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_DGRAM)[0]
            sock = socket.socket(family, socket.SOCK_DGRAM)
        except OSError as exc:
            self._set_state("error", f"cannot reach {self.host}:{self.port}: {exc}")
            raise
        try:
            sock.connect(address)  # UDP: fixes the peer, so only the robot's datagrams come in
            sock.setblocking(False)
        except OSError as exc:
            sock.close()
            self._set_state("error", f"cannot open a UDP socket to {self.host}:{self.port}: {exc}")
            raise
        self._link.attach(sock)
        self._seq, self._rearm, self._joints = 0, False, None
        with self._lock:
            self._last_error = None
        self._set_state("connected")
        self._link.start(self._run, f"joints {self.name}")

    def close(self) -> None:
        with self._wire:  # no command can slip out after the last stop
            with self._lock:
                was = self._state
                if was != "error":  # keep a failure visible after close; close is not a recovery
                    self._state = "disconnected"
            if was in ("connected", "stopped"):
                self._put_stop()  # leave the robot holding, not following a stream that went quiet
        self._link.stop(timeout=2.0)
        self._joints = None

    def send(self, command: JointCommand) -> None:
        with self._wire:
            if not self.delivering:
                return
            if self._rearm:
                if command.engaged:
                    self._count("held_until_disengaged")
                    return
                self._rearm = False
            sent = self._deliver(command)
        if sent:
            self._rate.record()
            with self._lock:
                self._sent += 1

    def _deliver(self, command: JointCommand) -> bool:
        """Put one command on the wire (the caller holds _wire); False if it did not go."""
        self._seq += 1
        try:
            data = encode({"type": "command", "seq": self._seq, "t_sent": time.monotonic(),
                           "q": [float(v) for v in command.q], "engaged": bool(command.engaged)})
        except ValueError:  # NaN or inf: the safety filter lets none through; never send one
            self._count("non_finite_commands")
            return False
        return self._put(data)

    def _halt(self) -> None:
        self._send_stop()

    def resume(self) -> None:
        with self._wire:
            with self._lock:
                resumed = self._state == "stopped"
            if resumed:
                self._rearm = True
            super().resume()

    def reported_state(self) -> tuple[np.ndarray, float] | None:
        """The joints and when they arrived: they age from then, not from being read."""
        joints = self._joints
        if joints is None or time.monotonic() - joints[2] > JOINTS_STALE_S:
            return None
        return joints[1].copy(), float(joints[2])

    # --- the wire ---

    def _send_stop(self) -> None:
        with self._wire:
            self._put_stop()

    def _put_stop(self) -> None:
        """The stop datagram (the caller holds _wire)."""
        self._stop_sent_at = time.monotonic()
        if self._put(encode({"type": "stop", "t_sent": self._stop_sent_at})):
            self._count("stops_sent")

    def _put(self, data: bytes) -> bool:
        sock = self._link.sock
        if sock is None:
            return False
        try:
            sock.send(data)
            return True
        except BlockingIOError:  # the kernel's buffer is full: drop it, the next one is newer
            self._count("send_buffer_full")
        except OSError:  # e.g. ICMP "port unreachable" from an earlier datagram: nobody listens
            self._count("send_errors")
        return False

    # --- the receiver thread ---

    def _run(self) -> None:
        sock = self._link.sock
        hello_at = -HELLO_EVERY_S  # the first hello goes at once
        try:
            while not self._closing.is_set():
                now = time.monotonic()
                unheard = self._joints is None or now - self._joints[2] > JOINTS_STALE_S
                if unheard and now - hello_at >= HELLO_EVERY_S:
                    hello_at = now
                    with self._wire:
                        self._put(encode({"type": "hello", "t_sent": now}))
                if self._state == "stopped" and now - self._stop_sent_at >= STOP_REPEAT_S:
                    self._send_stop()
                if self._link.readable(_POLL_S):
                    self._receive(sock)
        except Exception as exc:  # noqa: BLE001 - a bug here must show in status, not end silently
            if not self._closing.is_set():
                self._set_state("error", f"the receiver for {self.name} failed: {exc!r}")

    def _receive(self, sock: socket.socket) -> None:
        """Everything waiting on the socket, parsed; the newest valid joints kept."""
        buffer = bytearray(_RECV_BUFFER)
        while True:
            try:
                size = sock.recv_into(buffer)
            except BlockingIOError:
                return
            except OSError:  # "connection refused": an ICMP reply to our own datagram
                self._count("send_errors")
                return
            received = time.monotonic()
            result = parse_joints(bytes(buffer[:size]), self.n_joints)
            if isinstance(result, str):
                self._count(result)
                continue
            t, q = result
            last = self._joints
            if last is not None and t <= last[0] and received - last[2] <= JOINTS_STALE_S:
                self._count("out_of_order")  # UDP may reorder: an older state is not news
                continue
            q.flags.writeable = False
            self._joints = (t, q, received)

