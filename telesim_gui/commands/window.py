"""The commands that open a window: the teleoperation GUI itself (`telesim-gui` with no
subcommand) and `telesim-gui replay`."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from pathlib import Path

from telesim_gui.commands.common import bad

AUTOPILOT = "autopilot"
# Qt platforms that need no display server (the tests' offscreen, a framebuffer, a VNC server).
HEADLESS_PLATFORMS = ("offscreen", "minimal", "vnc", "linuxfb", "eglfs")
NO_DISPLAY_HINT = ("run it in a desktop session, under a virtual X server (xvfb-run telesim-gui), "
                   "or with QT_QPA_PLATFORM=offscreen for screenshots")


def gui(args) -> int:
    refused = refuse_autopilot_on_a_real_robot(args.gui_source, args.gui_output, args.allow_real_robot)
    if refused:
        return bad([refused])
    cameras = list(getattr(args, "gui_cameras", None) or [])
    refused_cameras = camera_problems(cameras)
    if refused_cameras:
        return bad(refused_cameras)
    no_display = display_problem()
    if no_display:
        return bad([no_display])
    from telesim_gui.ui.app import run_gui

    devices = {kind: spec for kind, spec in (("source", args.gui_source), ("output", args.gui_output),
                                              ("gripper", args.gui_gripper)) if spec}
    if cameras:
        devices["camera"] = cameras  # the Cameras dock's, in place of the remembered ones
    return run_gui(robot=args.robot, renderer=args.renderer, screenshot=args.screenshot, quit_after=args.quit_after,
                   devices=devices)


def replay(args) -> int:
    no_display = display_problem()
    if no_display:
        return bad([no_display])
    from telesim_gui.ui.replay.app import run_replay

    return run_replay(args.recording, quit_after=args.replay_quit_after or args.quit_after,
                      screenshot=args.replay_screenshot or args.screenshot,
                      robot=args.replay_robot or args.robot, renderer=args.renderer, play=args.play)


def refuse_autopilot_on_a_real_robot(source: str | None, output: str | None, allowed: bool) -> str | None:
    """Why the scripted operator may not start on this output, or None if it may.

    The autopilot is a program, not a person: on the twin it builds towers, on a real arm it
    would move the arm with nobody's hand on the clutch. So it drives a robot output that is not
    a simulation only when --allow-real-robot says someone means it.
    """
    if (source or "").strip().lower() != AUTOPILOT or not output or allowed:
        return None
    from telesim_gui.core.devices.registry import find

    try:
        entry = find("output", output)
    except ValueError as exc:
        return f"--output: {exc}"
    if entry.cls is not None and entry.cls.SIMULATED:
        return None
    return (f"--source autopilot: the autopilot would drive a real robot ({output}); "
            "give --allow-real-robot if that is meant")


def camera_problems(specs: list[str]) -> list[str]:
    """One line for each --camera that names no camera (checked before any window opens; a
    camera that is named well but cannot be opened is the Cameras dock's to show)."""
    from telesim_gui.core.devices.camera.camera_report import shown_spec
    from telesim_gui.core.devices.camera.camera_set import MAX_CAMERAS, spec_problem

    specs = [spec.strip() for spec in specs]
    problems = [f"--camera: {problem}" for problem in map(spec_problem, specs) if problem]
    repeated = sorted({shown_spec(s) for s in specs if specs.count(s) > 1})
    if repeated:
        problems.append(f"--camera: {', '.join(repeated)} given more than once")
    if len(specs) > MAX_CAMERAS:
        problems.append(f"--camera: {len(specs)} cameras given; the window shows at most {MAX_CAMERAS}")
    return problems


def display_problem(env=None, platform: str = sys.platform) -> str | None:
    """Why no window can be opened here, in one line, or None if a display is there.

    Checked before Qt is loaded: without a display, Qt's xcb plugin aborts the process (exit 134)
    with a message of its own ("Reinstalling the application may fix this problem"), which sends
    an experimenter looking for the wrong fault. Only Linux is checked (macOS and Windows always
    have their window system)."""
    env = os.environ if env is None else env
    if not platform.startswith("linux"):
        return None
    chosen = env.get("QT_QPA_PLATFORM", "").split(":")[0].strip().lower()
    if chosen in HEADLESS_PLATFORMS:
        return None
    display, wayland = env.get("DISPLAY", ""), _wayland_socket(env)
    if chosen == "wayland":
        return None if wayland else f"no Wayland display (WAYLAND_DISPLAY is unset): {NO_DISPLAY_HINT}"
    if chosen not in ("", "xcb"):
        return None  # a platform of the user's choosing: Qt says what it lacks
    if not display:
        if chosen == "" and wayland:
            return None
        return f"no display to open the window on (DISPLAY and WAYLAND_DISPLAY are unset): {NO_DISPLAY_HINT}"
    if chosen == "" and wayland:
        return None  # Qt may use Wayland; X is not needed
    return _x_problem(display)


def _wayland_socket(env) -> bool:
    name = env.get("WAYLAND_DISPLAY", "")
    if not name:
        return False
    runtime = env.get("XDG_RUNTIME_DIR", "")
    path = Path(name) if os.path.isabs(name) else Path(runtime or "/nonexistent") / name
    return path.exists() or not runtime  # without XDG_RUNTIME_DIR we cannot tell: let Qt try


def _x_problem(display: str) -> str | None:
    """The X server named by DISPLAY, and the library Qt's xcb plugin cannot start without."""
    if ctypes.util.find_library("xcb-cursor") is None:
        return ("the X11 library libxcb-cursor is missing, which Qt needs to open a window: install it "
                "(Debian/Ubuntu: apt-get install libxcb-cursor0)")
    x11 = ctypes.util.find_library("X11")
    if x11 is None:
        return None  # cannot ask the server without Xlib: Qt will
    try:
        xlib = ctypes.CDLL(x11)
        xlib.XOpenDisplay.restype = ctypes.c_void_p
        xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
        xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
        opened = xlib.XOpenDisplay(display.encode())
    except (OSError, AttributeError):
        return None
    if not opened:
        return f"cannot open the X display {display!r} (DISPLAY): is the X server running? {NO_DISPLAY_HINT}"
    xlib.XCloseDisplay(opened)
    return None
