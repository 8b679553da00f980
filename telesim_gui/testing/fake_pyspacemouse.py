"""A stand-in for pyspacemouse (3Dconnexion SpaceMouse over HID) — no SpaceMouse, nor the
hidapi library it reads through, is here.

It follows pyspacemouse 1.1 (JakubAndrysek/PySpaceMouse, pyspacemouse/pyspacemouse.py), only the
module-level calls the driver makes:
    open(callback=None, dof_callback=None, dof_callback_arr=None, button_callback=None,
         button_callback_arr=None, set_nonblocking_loop=True, device=None, path=None,
         DeviceNumber=0) -> DeviceSpec | None   (raises Exception("No device connected/supported!")
                                                 when no supported device is listed)
    read() -> SpaceNavigator(t, x, y, z, roll, pitch, yaw, buttons) | None (None: not open)
    close()
Axes are in -1…1 (the device's counts / 350, so a hard push can pass 1); `buttons` is a
ButtonState (a list of 0/1). `FakeSpaceMouse` is the device on the desk: tests set its
deflection and buttons, unplug it or make open() fail.
"""

from __future__ import annotations

import contextlib
import importlib.machinery
import sys
import threading
import time
import types
from collections import namedtuple
from collections.abc import Iterator

from telesim_gui.testing.modules import patched_modules

SpaceNavigator = namedtuple("SpaceNavigator", ["t", "x", "y", "z", "roll", "pitch", "yaw", "buttons"])


class ButtonState(list):
    def __int__(self):
        return sum((b << i) for (i, b) in enumerate(reversed(self)))


class DeviceSpec:
    """What open() returns (pyspacemouse's per-device object); the driver only tests it is truthy."""

    def __init__(self, name: str) -> None:
        self.name = name


class FakeSpaceMouse:
    AXES = ("x", "y", "z", "roll", "pitch", "yaw")

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.plugged_in = True
        self.open_raises = False  # open() raises as 1.1 does when list_devices() is empty
        self.unplug_raises: Exception | None = None  # read() raising, as a HID read can
        self.axes = dict.fromkeys(self.AXES, 0.0)
        self.buttons = [0, 0]
        self.is_open = False
        self.reads = 0
        self.calls: list[str] = []

    def set(self, **axes) -> None:
        with self.lock:
            unknown = set(axes) - set(self.AXES)
            assert not unknown, unknown
            self.axes.update(axes)

    def press(self, button: int, down: bool = True) -> None:
        with self.lock:
            self.buttons[button] = 1 if down else 0

    def module(self) -> types.ModuleType:
        mouse = self
        module = types.ModuleType("pyspacemouse", "stand-in for pyspacemouse")
        module.__spec__ = importlib.machinery.ModuleSpec("pyspacemouse", None)  # for find_spec
        module.SpaceNavigator, module.ButtonState, module.DeviceSpec = SpaceNavigator, ButtonState, DeviceSpec

        def open(callback=None, dof_callback=None, dof_callback_arr=None, button_callback=None,  # noqa: A001
                 button_callback_arr=None, set_nonblocking_loop=True, device=None, path=None,
                 DeviceNumber=0):  # noqa: N803 - the library's name
            with mouse.lock:
                mouse.calls.append("open")
                if mouse.open_raises:
                    raise Exception("No device connected/supported!")  # noqa: TRY002 - as 1.1 does
                if not mouse.plugged_in:
                    return None
                mouse.is_open = True
                return DeviceSpec("SpaceMouse Compact")

        def read():
            with mouse.lock:
                mouse.reads += 1
                if mouse.unplug_raises is not None:
                    raise mouse.unplug_raises
                if not mouse.is_open:
                    return None
                return SpaceNavigator(t=time.perf_counter(), buttons=ButtonState(mouse.buttons), **mouse.axes)

        def close():
            with mouse.lock:
                mouse.calls.append("close")
                mouse.is_open = False

        module.open, module.read, module.close = open, read, close
        return module


def install(monkeypatch, mouse: FakeSpaceMouse) -> None:
    monkeypatch.setitem(sys.modules, "pyspacemouse", mouse.module())


@contextlib.contextmanager
def installed(mouse: FakeSpaceMouse) -> Iterator[FakeSpaceMouse]:
    """`install` for the length of a `with`, outside pytest's monkeypatch."""
    with patched_modules({"pyspacemouse": mouse.module()}):
        yield mouse
