"""A stand-in for ur_rtde's Python modules `rtde_control` and `rtde_receive` — no UR controller
(nor URSim) can run here.

It follows the pybind11 bindings of ur_rtde 1.5/1.6 (src/rtde_python_bindings.cpp), only the
calls the driver makes, with their real signatures:
    RTDEControlInterface(hostname, frequency=-1.0, flags=FLAGS_DEFAULT, ur_cap_port=50002, rt_priority=0)
        servoJ(q, speed, acceleration, time, lookahead_time, gain) -> bool   (positional, no keywords)
        servoStop(a=10.0) -> bool, stopScript(), initPeriod(), waitPeriod(t_cycle_start),
        isConnected() -> bool, reconnect() -> bool, isProgramRunning() -> bool, disconnect(),
        setWatchdog(min_frequency=10.0) -> bool, kickWatchdog() -> bool
    RTDEReceiveInterface(hostname, frequency=-1.0, variables=[], verbose=False,
                         use_upper_range_registers=False, rt_priority=0)
        getActualQ() -> list[float], isConnected(), reconnect(), disconnect()
A constructor that cannot reach the controller raises RuntimeError (boost's system_error is a
std::runtime_error, which pybind11 turns into RuntimeError), as the real one does.

The simulated controller records every call with its arguments and time, moves the actual
joints towards the servoJ target with a first-order lag, and — like the real controller, which
protective-stops on a servoj step it cannot follow — faults on a step faster than the joint speed
limit: servoJ then returns False and the program is no longer running. `drop()` cuts the
connection, `restore()` lets reconnect() succeed again.

It enforces ur_rtde's RTDE watchdog as the controller does: its control script calls
`rtde_set_watchdog("input_int_register_0", min_frequency, "stop")`, so once setWatchdog() is
called, a gap longer than 1 / min_frequency between two inputs from the client (a kick, or any
command — each writes that register) stops the program and with it the robot. A thread of its
own plays the controller's clock, so a client that died — and sends nothing more — is stopped
too. The stop is recorded in `watchdog_stops`; servoJ and kicks are refused from then on until
the script runs again (a new connection, or reconnect()) and the watchdog is set again. Stopping
the script (stopScript) removes the watchdog, as any program stop does on the controller.
`pause_client()` freezes the client's waitPeriod(), as SIGSTOP would freeze its process.
"""

from __future__ import annotations

import contextlib
import importlib.machinery
import sys
import threading
import time
import types
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from telesim_gui.testing.modules import patched_modules


@dataclass(frozen=True)
class Call:
    name: str
    args: tuple
    t: float  # time.monotonic() of the call


@dataclass(frozen=True)
class WatchdogStop:
    """The controller stopped the robot because the client went quiet."""

    last_input: float  # time.monotonic() of the client's last input before the stop
    at: float  # when the controller acts: last_input + 1 / min_frequency
    q: tuple[float, ...]  # where the robot was held


class FakeUrController:
    def __init__(self, q0, speed_limit: float = 3.14, time_constant_s: float = 0.02) -> None:
        self.q_actual = np.array(q0, dtype=float)
        self.q_target = self.q_actual.copy()
        self.speed_limit = speed_limit  # rad/s, every joint (UR3 wrists: 6.28, base: 3.14)
        self.tau = time_constant_s
        self.calls: list[Call] = []
        self.lock = threading.Lock()
        self.reachable = True
        self.links = {"control": False, "receive": False}  # two sockets, as in ur_rtde
        self.program_running = False
        self.fault: str | None = None
        self.refuse_with: str | None = None  # constructors raise RuntimeError(this)
        self._last_step: np.ndarray | None = None  # last servoJ target, None after a stop
        self._moved_at = time.monotonic()
        self.watchdog_supported = True  # False: setWatchdog fails, as on a script without it
        self.watchdog_hz: float | None = None  # armed at this minimum frequency, or None
        self.last_input = 0.0  # time.monotonic() of the client's last input
        self.watchdog_stops: list[WatchdogStop] = []
        self.client_running = threading.Event()
        self.client_running.set()

    # --- for tests ---

    def names(self) -> list[str]:
        with self.lock:
            return [c.name for c in self.calls]

    def calls_named(self, name: str) -> list[Call]:
        with self.lock:
            return [c for c in self.calls if c.name == name]

    def drop(self) -> None:
        with self.lock:
            self.reachable = False
            self.links = dict.fromkeys(self.links, False)

    def restore(self) -> None:
        with self.lock:
            self.reachable = True

    def pause_client(self) -> None:
        self.client_running.clear()

    def resume_client(self) -> None:
        self.client_running.set()

    # --- the controller ---

    def record(self, name: str, *args) -> None:
        with self.lock:
            self.calls.append(Call(name, args, time.monotonic()))

    def _advance(self) -> None:
        now = time.monotonic()
        alpha = 1.0 - np.exp(-(now - self._moved_at) / self.tau)
        self.q_actual = self.q_actual + alpha * (self.q_target - self.q_actual)
        self._moved_at = now

    def open(self, link: str) -> None:
        with self.lock:
            if self.refuse_with is not None or not self.reachable:
                raise RuntimeError(self.refuse_with or "connect: Connection refused")
            self.links[link] = True
            if link == "control":  # the control interface uploads and starts its script
                self.program_running = True

    def reconnect(self, link: str) -> bool:
        self.record(f"{link}.reconnect")
        with self.lock:
            if self.reachable:
                self.links[link] = True
                if link == "control":
                    self.program_running = True
            return self.links[link]

    def servo_j(self, q, dt: float) -> bool:
        q = np.asarray(q, dtype=float)
        with self.lock:
            if not (self.links["control"] and self.program_running):
                return False
            self.last_input = time.monotonic()
            self._advance()
            start = self.q_actual if self._last_step is None else self._last_step
            if np.any(np.abs(q - start) / dt > self.speed_limit):
                self.fault = "joint speed limit exceeded"
                self.program_running = False  # a protective stop ends the control script
                return False
            self.q_target = q
            self._last_step = q
            return True

    def servo_stop(self) -> bool:
        with self.lock:
            if self.links["control"]:
                self.last_input = time.monotonic()
            self._hold()
            return self.links["control"]

    def _hold(self) -> None:
        self._advance()
        self.q_target = self.q_actual.copy()
        self._last_step = None

    def stop_script(self) -> None:
        with self.lock:
            self.program_running = False
            self.watchdog_hz = None  # every watchdog goes with the program that set it

    # --- the RTDE watchdog ---

    def set_watchdog(self, min_frequency: float) -> bool:
        with self.lock:
            if not (self.links["control"] and self.program_running and self.watchdog_supported) \
                    or not min_frequency > 0:
                return False
            start = self.watchdog_hz is None
            self.watchdog_hz = float(min_frequency)
            self.last_input = time.monotonic()
        if start:
            threading.Thread(target=self._watch, name="fake UR watchdog", daemon=True).start()
        return True

    def kick_watchdog(self) -> bool:
        with self.lock:
            if not (self.links["control"] and self.program_running):
                return False
            self.last_input = time.monotonic()
            return True

    def _watch(self) -> None:
        """The controller's side: stop the program once the client has been quiet too long."""
        while True:
            time.sleep(0.002)
            with self.lock:
                if self.watchdog_hz is None or not self.program_running:
                    self.watchdog_hz = None
                    return
                limit = 1.0 / self.watchdog_hz
                if time.monotonic() - self.last_input <= limit:
                    continue
                self._hold()
                self.program_running = False
                self.fault = "RTDE watchdog: no input from the client"
                self.watchdog_hz = None
                self.watchdog_stops.append(WatchdogStop(self.last_input, self.last_input + limit,
                                                        tuple(float(v) for v in self.q_actual)))
                self.calls.append(Call("watchdog stop", (), time.monotonic()))
                return

    def actual_q(self) -> list[float]:
        with self.lock:
            if not self.links["receive"]:
                raise RuntimeError("RTDE receive: not connected")
            self._advance()
            return [float(v) for v in self.q_actual]


class _Control:
    """rtde_control.RTDEControlInterface; `ctl` is the controller it talks to."""

    ctl: FakeUrController
    FLAGS_DEFAULT = 0x01 | 0x10  # FLAG_UPLOAD_SCRIPT | FLAG_...; only passed through

    def __init__(self, hostname, frequency=-1.0, flags=FLAGS_DEFAULT, ur_cap_port=50002, rt_priority=0):
        self.ctl.record("RTDEControlInterface", hostname, frequency)
        self.ctl.open("control")
        self._period = 1.0 / (frequency if frequency > 0 else 500.0)

    def servoJ(self, q, speed, acceleration, time_, lookahead_time, gain, /):
        self.ctl.record("servoJ", list(q), speed, acceleration, time_, lookahead_time, gain)
        return self.ctl.servo_j(q, time_)

    def servoStop(self, a=10.0):
        self.ctl.record("servoStop", a)
        return self.ctl.servo_stop()

    def stopScript(self):
        self.ctl.record("stopScript")
        self.ctl.stop_script()

    def setWatchdog(self, min_frequency=10.0):
        self.ctl.record("setWatchdog", min_frequency)
        return self.ctl.set_watchdog(min_frequency)

    def kickWatchdog(self):
        self.ctl.record("kickWatchdog")
        return self.ctl.kick_watchdog()

    def initPeriod(self):
        return time.monotonic()  # the real one returns a steady_clock time point: opaque

    def waitPeriod(self, t_cycle_start):
        self.ctl.client_running.wait()  # a paused client is stuck here, as a stopped process is
        remaining = t_cycle_start + self._period - time.monotonic()
        if remaining > 0:
            time.sleep(remaining)

    def isConnected(self):
        return self.ctl.links["control"]

    def isProgramRunning(self):
        return self.ctl.links["control"] and self.ctl.program_running

    def reconnect(self):
        return self.ctl.reconnect("control")

    def disconnect(self):
        self.ctl.record("disconnect")


class _Receive:
    """rtde_receive.RTDEReceiveInterface; `ctl` is the controller it talks to."""

    ctl: FakeUrController

    def __init__(self, hostname, frequency=-1.0, variables=(), verbose=False,
                 use_upper_range_registers=False, rt_priority=0):
        self.ctl.record("RTDEReceiveInterface", hostname, frequency)
        self.ctl.open("receive")

    def getActualQ(self):
        return self.ctl.actual_q()

    def isConnected(self):
        return self.ctl.links["receive"]

    def reconnect(self):
        return self.ctl.reconnect("receive")

    def disconnect(self):
        self.ctl.record("receive.disconnect")


def make_modules(ctl: FakeUrController) -> tuple[types.ModuleType, types.ModuleType]:
    """The two modules, bound to `ctl`."""
    control = types.ModuleType("rtde_control", "stand-in for ur_rtde's rtde_control")
    control.RTDEControlInterface = type("RTDEControlInterface", (_Control,), {"ctl": ctl})
    receive = types.ModuleType("rtde_receive", "stand-in for ur_rtde's rtde_receive")
    receive.RTDEReceiveInterface = type("RTDEReceiveInterface", (_Receive,), {"ctl": ctl})
    for module in (control, receive):
        # importlib.util.find_spec (Driver.unavailable) reads a module's __spec__ from sys.modules.
        module.__spec__ = importlib.machinery.ModuleSpec(module.__name__, None)
    return control, receive


def install(monkeypatch, ctl: FakeUrController) -> None:
    control, receive = make_modules(ctl)
    monkeypatch.setitem(sys.modules, "rtde_control", control)
    monkeypatch.setitem(sys.modules, "rtde_receive", receive)


@contextlib.contextmanager
def installed(ctl: FakeUrController) -> Iterator[FakeUrController]:
    """`install` for the length of a `with`, outside pytest's monkeypatch."""
    control, receive = make_modules(ctl)
    with patched_modules({"rtde_control": control, "rtde_receive": receive}):
        yield ctl
