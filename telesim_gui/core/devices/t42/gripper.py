"""The T42 gripper over USB serial, driving the lab's unchanged firmware
(docs/t42-serial-protocol.md).

One thread owns the port: it resends the latest command every 10 ms, as the original host did
(the firmware expects the stream), reads the `Pose/` and `Load/` lines back twice as often, and
enforces the force limit the firmware lacks. The pipeline's send() only leaves the command in a
slot, so nothing it calls waits on the wire. A lost port (unplugged, reset) is shown as "error"
and reopened every half second until it is back.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
import time
from dataclasses import dataclass

from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.gripper_output import GripperOutput
from telesim_gui.core.devices.t42 import protocol
from telesim_gui.core.devices.t42.port_finder import AUTO, find_port, parse_usb_id
from telesim_gui.core.devices.t42.protocol import FINGERS, LoadReading, PoseReading, PwmReading
from telesim_gui.core.messages.command import GripperCommand

COMMAND_PERIOD_S = 0.01  # the original host's 100 Hz
POLL_S = 0.005  # reading twice per command: the force limit reacts to a load line within ~5 ms
RETRY_S = 0.5  # between attempts to reopen a lost port
VANISH_CHECK_S = 0.5  # how often to look whether the device node is still there
WRITE_TIMEOUT_S = 0.2  # a board that stops draining its buffer is as good as unplugged
MAX_LINE = 128  # far longer than any firmware line: a run with no newline is noise
OPENING_DEADBAND = 0.5  # command units: a finger this far past its goal is being opened


@dataclass(frozen=True)
class FingerState:
    position: float | None  # command units: the finger's degrees minus its offset
    load_pct: float | None  # |present load|, % of the motor's maximum
    limited: bool  # held by the host's force limit until the command opens past `held_at`
    held_at: float | None


class T42Gripper(GripperOutput):
    SCHEME, TITLE = "t42", "T42 gripper (serial)"
    REQUIRES = ("serial",)
    INSTALL_HINT = "pip install pyserial"
    PARAMS = (
        Param("port", default=AUTO, where="arg",
              help="serial port (/dev/ttyACM0, COM3), or auto: the one Arduino with a known USB id"),
        Param("baud", int, 115200, help="the firmware's baud rate"),
        Param("vid", default=None, help="auto: match this USB vendor id (hex) instead of the known boards"),
        Param("pid", default=None, help="auto: match this USB product id (hex)"),
    )

    @classmethod
    def create(cls, values, context):
        return cls(**values, gripper=context.profile.gripper)

    def __init__(self, port: str = AUTO, baud: int = 115200, vid: str | None = None,
                 pid: str | None = None, gripper=None, offsets: dict[str, float] | None = None):
        if isinstance(baud, bool) or not isinstance(baud, int) or baud <= 0:
            raise ValueError(f"baud: {baud!r} is not a positive whole number")
        parse_usb_id("vid", vid), parse_usb_id("pid", pid)  # a typo fails here, not at connect
        super().__init__(f"t42:{port or AUTO}")
        self.port, self.baud, self.vid, self.pid = port or AUTO, baud, vid, pid
        self.gripper = gripper
        lo = max(gripper.command_min, protocol.FINGER_MIN_DEG) if gripper else protocol.FINGER_MIN_DEG
        hi = min(gripper.command_max, protocol.FINGER_MAX_DEG) if gripper else protocol.FINGER_MAX_DEG
        self._range = (lo, hi)
        self._offsets = dict(protocol.DEFAULT_OFFSETS)
        self.set_offsets(**{**(dict(gripper.offsets) if gripper else {}), **(offsets or {})})
        self._serial = None
        self._device: str | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._wake = threading.Event()
        # Shared with the I/O thread by whole-object assignment only, so no reader waits.
        self._command: GripperCommand | None = None
        self._halted = False
        self._halt_pending = False
        self._held: dict[str, float] = {}
        self._pose: PoseReading | None = None
        self._load: LoadReading | None = None
        self._pwm: PwmReading | None = None

    # --- what the app calls -------------------------------------------------------------

    def connect(self) -> None:
        """Open the port and start streaming; ConnectionError with one clear message if the
        port cannot be found or opened (then state "error", and no retrying)."""
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        try:
            self._serial = self._open()
        except (OSError, ValueError) as exc:
            self._set_state("error", str(exc))
            raise ConnectionError(str(exc)) from None
        self._halted = self._halt_pending = False
        self._command, self._held = None, {}
        self._clear_readings()
        self._set_state("connected")
        self._thread = threading.Thread(target=self._run, name=f"gripper {self.name}", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout=2.0)
        self._close_serial()
        self._clear_readings()
        self._set_state("disconnected")

    def stop(self) -> None:
        # Also while unplugged: the E-stop must still hold when the board comes back.
        self._halted = True
        self._command = None
        super().stop()

    def resume(self) -> None:
        self._command = None  # a command from before the E-stop is not the operator's wish now
        self._halted = self._halt_pending = False
        super().resume()

    def _halt(self) -> None:
        self._halt_pending = True
        self._halted = True
        self._command = None
        self._wake.set()

    def _deliver(self, command: GripperCommand, t: float) -> None:
        if not (math.isfinite(command.position) and not math.isnan(command.force_limit_pct)):
            self._count("bad_command")
            return
        self._command = command

    def position_and_load(self) -> tuple[float | None, float | None]:
        pose, load, offsets = self._pose, self._load, self._offsets
        position = None
        if pose is not None:
            position = sum(pose.degrees(f) - offsets[f] for f in FINGERS) / len(FINGERS)
        load_pct = max(load.percent(f) for f in FINGERS) if load is not None else None
        return position, load_pct

    def fingers(self) -> dict[str, FingerState]:
        pose, load, offsets, held = self._pose, self._load, self._offsets, self._held
        return {f: FingerState(None if pose is None else pose.degrees(f) - offsets[f],
                               None if load is None else load.percent(f), f in held, held.get(f))
                for f in FINGERS}

    def pwm(self) -> PwmReading | None:
        """The last `Error/` line: the motors' PWM limit and present PWM, raw."""
        return self._pwm

    @property
    def offsets(self) -> dict[str, float]:
        return dict(self._offsets)

    def apply_settings(self, gripper) -> None:
        """Offsets calibrated in the window's Gripper panel reach the fingers at the next command."""
        self.set_offsets(**{f: v for f, v in gripper.offsets.items() if f in ("left", "right")})

    def set_offsets(self, left: float | None = None, right: float | None = None) -> None:
        """New finger offsets (degrees), used from the next command on (calibration)."""
        new = dict(self._offsets)
        for finger, value in (("left", left), ("right", right)):
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"{finger} offset: {value!r} is not a finite number of degrees")
            new[finger] = float(value)
        self._offsets = new

    # --- the I/O thread -----------------------------------------------------------------

    def _open(self):
        import serial  # pyserial; imported here like every driver's library

        device = find_port(self.port, parse_usb_id("vid", self.vid), parse_usb_id("pid", self.pid))
        self._device = device
        try:
            return serial.Serial(device, self.baud, timeout=0, write_timeout=WRITE_TIMEOUT_S,
                                 exclusive=True if os.name == "posix" else None)
        except (OSError, ValueError) as exc:  # SerialException is an OSError
            raise ConnectionError(f"T42 on {device}: cannot open the port ({exc})") from None

    def _run(self) -> None:
        buffer = bytearray()
        next_send = next_check = time.monotonic()
        try:
            while not self._stop.is_set():
                ser = self._serial
                if ser is None:
                    self._reconnect()
                    buffer.clear()
                    continue
                try:
                    self._read(ser, buffer)
                    now = time.monotonic()
                    if now >= next_send:
                        self._send_due(ser)
                        next_send += COMMAND_PERIOD_S
                        if next_send <= now:  # fell behind (a stall): no burst to catch up
                            next_send = now + COMMAND_PERIOD_S
                    if now >= next_check:
                        next_check = now + VANISH_CHECK_S
                        self._check_present()
                except OSError as exc:  # pyserial's SerialException included
                    if not self._stop.is_set():
                        self._unplugged(exc)
                    continue
                except Exception as exc:  # noqa: BLE001 - a bug here must not end the stream
                    self._count("internal_error")
                    with self._lock:
                        self._last_error = f"T42 driver error: {exc!r}"
                self._wake.wait(min(POLL_S, max(next_send - time.monotonic(), 0.0)))
                self._wake.clear()
        finally:
            self._close_serial()

    def _read(self, ser, buffer: bytearray) -> None:
        data = ser.read(4096)  # timeout=0: whatever has arrived, at once
        if not data:
            return
        buffer += data
        while (end := buffer.find(b"\n")) >= 0:
            line = bytes(buffer[:end])
            del buffer[:end + 1]
            self._on_line(line)
        if len(buffer) > MAX_LINE:
            buffer.clear()
            self._count("garbage")

    def _on_line(self, line: bytes) -> None:
        if not line.strip():
            return  # a blank line between boot messages says nothing
        reading = protocol.parse_line(line)
        if reading is None:
            self._count("garbage")
        elif isinstance(reading, PoseReading):
            self._pose = reading
        elif isinstance(reading, LoadReading):
            self._load = reading
            self._limit_force(reading)
        else:
            self._pwm = reading

    def _finger_position(self, finger: str) -> float | None:
        pose = self._pose
        return None if pose is None else pose.degrees(finger) - self._offsets[finger]

    def _clamp(self, position: float) -> float:
        lo, hi = self._range
        return min(max(position, lo), hi)

    def _limit_force(self, load: LoadReading) -> None:
        """A finger not being opened whose load passes the command's limit stops where it is.

        A finger that reached its goal counts too: between two load lines a fast finger can pass
        the limit and arrive (seen under load, reports 15 ms apart), and it must still be held
        there, or the next, tighter close would squeeze on. Only a finger being opened is let be:
        its load is still high for a moment as it backs off the object."""
        command = self._command
        if command is None:
            return
        goal = self._clamp(command.position)
        for finger in FINGERS:
            present = self._finger_position(finger)
            if finger in self._held or present is None:
                continue
            if goal > present - OPENING_DEADBAND and load.percent(finger) > command.force_limit_pct:
                self._held = {**self._held, finger: self._clamp(present)}
                self._count("force_limited")

    def _goals(self, command: GripperCommand) -> dict[str, float]:
        goal = self._clamp(command.position)
        goals = {}
        for finger in FINGERS:
            held = self._held.get(finger)
            if held is not None and goal < held:  # opening again: the limit lets go
                self._held = {f: v for f, v in self._held.items() if f != finger}
                held = None
            goals[finger] = goal if held is None else held
        return goals

    def _send_due(self, ser) -> None:
        if self._halted:
            if self._halt_pending:  # once: where the fingers are now, then silence
                self._halt_pending = False
                right, left = self._finger_position("right"), self._finger_position("left")
                if right is not None and left is not None:
                    ser.write(protocol.format_command(right, left, self._offsets))
            return
        command = self._command
        if command is None:
            return  # nothing asked yet: the firmware holds its last goal
        goals = self._goals(command)
        ser.write(protocol.format_command(goals["right"], goals["left"], self._offsets))

    def _check_present(self) -> None:
        # A USB adapter pulled out can leave an open descriptor that fails only later.
        device = self._device
        if os.name == "posix" and device and device.startswith("/") and not os.path.exists(device):
            raise OSError(f"{device} is gone")

    def _unplugged(self, exc: BaseException) -> None:
        self._close_serial()
        self._clear_readings()
        self._command, self._held = None, {}  # positions are unknown until the board is back
        self._set_state("error", f"T42 on {self._device}: unplugged — reconnecting ({exc})")

    def _reconnect(self) -> None:
        if self._stop.wait(RETRY_S):
            return
        try:
            ser = self._open()  # in auto mode this scans the USB ids again
        except (OSError, ValueError):
            return  # still gone; the "unplugged" message stays
        if self._stop.is_set():
            ser.close()
            return
        self._serial = ser
        self._count("reconnects")
        self._set_state("stopped" if self._halted else "connected")

    def _close_serial(self) -> None:
        ser, self._serial = self._serial, None
        if ser is not None:
            with contextlib.suppress(Exception):
                ser.close()

    def _clear_readings(self) -> None:
        self._pose = self._load = self._pwm = None
