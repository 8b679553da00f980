"""A stand-in for the T42 gripper's Arduino running the lab's firmware, on a pseudo-terminal:
no gripper can be plugged in here, so the tests drive the real driver against this instead.

It speaks the firmware's protocol (docs/t42-serial-protocol.md) from its own thread:
takes `Right:<ticks>,Left:<ticks>` goals, moves each finger towards its goal at a finite speed,
and reports `Pose/…` and `Load/…` lines (and now and then `Error/…`) at `report_hz`. A cube sits
between the fingers: past `contact_deg` (motor degrees) a finger's load rises by
`load_per_deg` raw units (0.1 %) per degree, as a finger squeezing an object would; the two
motors are mirrored, so the left load is reported negative. It prints boot text first, can
inject garbage, and can be unplugged (port closed, its path gone) and plugged back (a new pty
behind the same path, as /dev/serial/by-id/… does for a real board).

An UNO resets when the host opens its port and only then prints its boot text; a pty cannot
tell when it is opened, so the stand-in stays silent until the host's first bytes arrive and
takes those as the reset (what came before is lost, as in the real bootloader).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import select
import threading
import time
import tty
from pathlib import Path

TICKS_PER_180 = 4095
BOOT_TEXT = b"\r\nT42 gripper v1.2\r\nI2C master, slave at 4\r\nReady"  # last line cut short, as a reset leaves it
_COMMAND = re.compile(rb"Right:([0-9]+),Left:([0-9]+)")


def ticks(degrees: float) -> int:
    return round(degrees * TICKS_PER_180 / 180.0)


def degrees(ticks_: int) -> float:
    return ticks_ * 180.0 / TICKS_PER_180


class ArduinoT42:
    def __init__(self, directory: Path, contact_deg: float = 75.0, speed_deg_s: float = 150.0,
                 load_per_deg: float = 100.0, report_hz: float = 100.0,
                 start_deg: dict[str, float] | None = None):
        self.path = Path(directory) / "usb-Arduino_Uno_T42-if00"
        self.contact_deg = contact_deg
        self.speed = speed_deg_s
        self.load_per_deg = load_per_deg
        self.period = 1.0 / report_hz
        self.lock = threading.Lock()
        self.position = dict(start_deg or {"right": 10.0, "left": 20.0})  # motor degrees
        self.goal = dict(self.position)
        self.received: list[tuple[float, bytes]] = []  # (monotonic time, line without "\n")
        self._master: int | None = None
        self._slave: int | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # --- the test's controls ---

    def plug(self) -> ArduinoT42:
        master, slave = os.openpty()
        tty.setraw(slave)  # no "\n" → "\r\n" translation, no echo: bytes as a UART carries them
        fcntl.fcntl(master, fcntl.F_SETFL, fcntl.fcntl(master, fcntl.F_GETFL) | os.O_NONBLOCK)
        self._master, self._slave = master, slave
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()
        self.path.symlink_to(os.ttyname(slave))
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="arduino-t42 stand-in", daemon=True)
        self._thread.start()
        return self

    def unplug(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None

    close = unplug

    def inject(self, data: bytes) -> None:
        """Raw bytes on the wire, as noise or a confused board would send them."""
        self._write(data)

    def commands(self) -> list[tuple[float, int, int]]:
        """The well-formed commands received: (time, right ticks, left ticks)."""
        with self.lock:
            lines = list(self.received)
        out = []
        for t, line in lines:
            match = _COMMAND.fullmatch(line)
            if match:
                out.append((t, int(match[1]), int(match[2])))
        return out

    def lines(self) -> list[bytes]:
        with self.lock:
            return [line for _, line in self.received]

    def finger(self, name: str) -> float:
        with self.lock:
            return self.position[name]

    def load_raw(self, name: str) -> int:
        with self.lock:
            return self._load(name)

    # --- the firmware ---

    def _load(self, name: str) -> int:
        squeeze = max(self.position[name] - self.contact_deg, 0.0)
        raw = round(min(squeeze * self.load_per_deg, 1000.0))
        return raw if name == "right" else -raw

    def _write(self, data: bytes) -> None:
        if self._master is None:
            return
        with contextlib.suppress(BlockingIOError, OSError):  # nobody reading: the UART drops it
            os.write(self._master, data)

    def _run(self) -> None:
        booted = False
        pending = bytearray()
        last = time.monotonic()
        next_report = last
        reports = 0
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], max(next_report - time.monotonic(), 0))
            if ready:
                try:
                    pending += os.read(self._master, 4096)
                except (BlockingIOError, InterruptedError):
                    pass
                except OSError:  # the host side closed (EIO): wait for it to reopen
                    time.sleep(0.01)
                if not booted and pending:
                    booted = True
                    pending.clear()
                    self._write(BOOT_TEXT)
                self._take_lines(pending)
            now = time.monotonic()
            if not booted:
                next_report = now + self.period
                continue
            if now < next_report:
                continue
            next_report = now + self.period
            with self.lock:
                self._move(now - last)
                right, left = ticks(self.position["right"]), ticks(self.position["left"])
                load_r, load_l = self._load("right"), self._load("left")
            last = now
            report = f"Pose/Right:{right},Left:{left}\nLoad/Right:{load_r},Left:{load_l}\n"
            reports += 1
            if reports % 10 == 0:
                report += "Error/Pose:885,Load:0\n"
            self._write(report.encode("ascii"))

    def _take_lines(self, pending: bytearray) -> None:
        now = time.monotonic()
        while (end := pending.find(b"\n")) >= 0:
            line = bytes(pending[:end])
            del pending[:end + 1]
            with self.lock:
                self.received.append((now, line))
                match = _COMMAND.fullmatch(line)
                if match:
                    self.goal = {"right": degrees(int(match[1])), "left": degrees(int(match[2]))}

    def _move(self, dt: float) -> None:
        step = self.speed * dt
        for name, goal in self.goal.items():
            here = self.position[name]
            self.position[name] = here + max(-step, min(step, goal - here))
