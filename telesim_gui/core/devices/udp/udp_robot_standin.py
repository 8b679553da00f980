"""A STAND-IN for a robot controller that speaks the udp-robot protocol (udp_robot_output.py,
docs/udp-robot.md) — no robot can run here, so the benchmarks and tests talk to this instead.

It listens on a loopback UDP port, follows each command with a first-order lag (as a servo loop
would), publishes where it is 125 times a second to whoever spoke to it last, and obeys "stop":
it holds where it is from the moment the datagram arrives until a disengaged command re-arms it.
It records every command (seq, t_sent, arrival) and every stop (t_sent, arrival), on this
machine's time.monotonic(), so a caller can say how long a stop took to arrive and whether any
command was sent after it should have stopped.

Like a real servo controller (Baxter's joint command timeout, the UR's RTDE watchdog) it also
stops by itself when commands stop coming for `command_timeout_s`: a pipeline that dies mid-motion
leaves the robot holding, and `timeouts` says when that happened.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from telesim_gui.core.devices.udp.socket_thread import SocketThread
from telesim_gui.core.devices.udp.udp_robot_output import encode

MAX_RECORDS = 1_000_000  # ~30 min of commands at 500 Hz
_RECV_BUFFER = 65536


@dataclass(frozen=True)
class CommandArrival:
    seq: int
    t_sent: float
    arrived: float
    engaged: bool


@dataclass(frozen=True)
class StopArrival:
    t_sent: float
    arrived: float


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def parse_from_output(data: bytes, n_joints: int) -> dict | str:
    """A datagram from the output -> the message, or why it is dropped. Never raises."""
    try:
        obj = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return "not_json"
    if not isinstance(obj, dict) or obj.get("type") not in ("command", "stop", "hello"):
        return "unknown_type"
    if not _number(obj.get("t_sent")):
        return "bad_t_sent"
    if obj["type"] == "command":
        q, seq = obj.get("q"), obj.get("seq")
        if not (isinstance(seq, int) and not isinstance(seq, bool)) or not isinstance(obj.get("engaged"), bool):
            return "bad_command"
        if not isinstance(q, list) or len(q) != n_joints or not all(_number(v) for v in q):
            return "bad_joints"
    return obj


class UdpRobotStandIn:
    """The stand-in robot controller; start() it, then point `udp-robot://HOST:PORT` at
    `address`. Thread-safe to read from any thread."""

    def __init__(self, start_q, host: str = "127.0.0.1", port: int = 0,
                 time_constant_s: float = 0.03, rate_hz: float = 125.0, command_timeout_s: float = 0.2):
        self.n_joints = len(start_q)
        self._q = np.array(start_q, dtype=float)
        self._target = self._q.copy()
        self._tau, self._period = time_constant_s, 1.0 / rate_hz
        self._bind = (host, port)
        self._link = SocketThread()  # the socket and the thread that reads it
        self._closing = self._link.stopping
        self._changed = threading.Condition()
        self._commands: deque[CommandArrival] = deque(maxlen=MAX_RECORDS)
        self._stops: deque[StopArrival] = deque(maxlen=MAX_RECORDS)
        self.counts: Counter[str] = Counter()  # datagrams dropped, by reason; joint states sent
        self.holding = False  # a stop arrived; no command is followed until a disengaged one
        self.command_timeout_s = command_timeout_s
        self.timeouts: list[float] = []  # when commands stopped coming and it held by itself
        self._last_command_at: float | None = None
        self._peer: tuple | None = None

    @property
    def address(self) -> tuple[str, int]:
        assert self._link.sock is not None, "start() the stand-in first"
        return self._link.sock.getsockname()[:2]

    @property
    def q(self) -> np.ndarray:
        with self._changed:
            return self._q.copy()

    def start(self) -> UdpRobotStandIn:
        sock = socket.socket(socket.AF_INET6 if ":" in self._bind[0] else socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(self._bind)
        sock.setblocking(False)
        self._link.attach(sock)
        self._link.start(self._run, "udp-robot stand-in")
        return self

    def close(self) -> None:
        self._link.stop(timeout=2.0)

    def __enter__(self) -> UdpRobotStandIn:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.close()

    # --- what it recorded ---

    def commands(self) -> list[CommandArrival]:
        with self._changed:
            return list(self._commands)

    def stops(self) -> list[StopArrival]:
        with self._changed:
            return list(self._stops)

    def commands_sent_after(self, t: float) -> int:
        """Command datagrams whose t_sent is later than `t` (searched from the newest)."""
        with self._changed:
            n = 0
            for arrival in reversed(self._commands):
                if arrival.t_sent <= t:
                    break
                n += 1
            return n

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Block until predicate() (checked on each datagram) holds, or `timeout` s pass."""
        end = time.monotonic() + timeout
        with self._changed:
            while not predicate():
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._changed.wait(left)
            return True

    def first_stop_after(self, t: float, timeout: float) -> StopArrival | None:
        """The first stop that arrived after `t`, waiting up to `timeout` s for one."""
        def found():
            return next((s for s in self._stops if s.arrived > t), None)
        with self._changed:
            self._changed.wait_for(lambda: found() is not None or self._closing.is_set(), timeout)
            return found()

    def last_command(self) -> CommandArrival | None:
        with self._changed:
            return self._commands[-1] if self._commands else None

    # --- the controller's thread ---

    def _run(self) -> None:
        sock = self._link.sock
        buffer = bytearray(_RECV_BUFFER)
        tick = last = time.monotonic()
        while not self._closing.is_set():
            if self._link.readable(max(tick - time.monotonic(), 0.0)):
                self._drain(sock, buffer)
            now = time.monotonic()
            if now >= tick:
                self._check_timeout(now)
                self._servo(now - last)
                last, tick = now, max(tick + self._period, now)
                self._publish(sock, now)

    def _drain(self, sock: socket.socket, buffer: bytearray) -> None:
        while True:
            try:
                size, peer = sock.recvfrom_into(buffer)
            except BlockingIOError:
                return
            except OSError:  # an ICMP "unreachable" for a joint state nobody took
                self.counts["unreachable"] += 1
                return
            arrived = time.monotonic()
            message = parse_from_output(bytes(buffer[:size]), self.n_joints)
            if isinstance(message, str):
                self.counts[message] += 1
                continue
            with self._changed:
                self._peer = peer
                self._take(message, arrived)
                self._changed.notify_all()

    def _take(self, message: dict, arrived: float) -> None:
        if message["type"] == "stop":
            self._stops.append(StopArrival(message["t_sent"], arrived))
            self.holding = True
            self._target = self._q.copy()  # a protective stop: hold here
        elif message["type"] == "command":
            self._commands.append(CommandArrival(message["seq"], message["t_sent"], arrived, message["engaged"]))
            self._last_command_at = arrived
            if self.holding and not message["engaged"]:
                self.holding = False  # re-armed: the operator has let go
            if not self.holding:
                self._target = np.array(message["q"], dtype=float)

    def _check_timeout(self, now: float) -> None:
        with self._changed:
            last = self._last_command_at
            if self.holding or last is None or now - last <= self.command_timeout_s:
                return
            self.holding = True
            self._target = self._q.copy()
            self.timeouts.append(now)
            self._changed.notify_all()

    def _servo(self, dt: float) -> None:
        with self._changed:
            alpha = 1.0 - math.exp(-dt / self._tau) if dt > 0 else 0.0
            self._q = self._q + alpha * (self._target - self._q)

    def _publish(self, sock: socket.socket, now: float) -> None:
        with self._changed:
            peer, q = self._peer, self._q.tolist()
        if peer is None:
            return
        try:
            sock.sendto(encode({"type": "joints", "t": now, "q": q}), peer)
            self.counts["joints_sent"] += 1
        except OSError:
            self.counts["unreachable"] += 1
