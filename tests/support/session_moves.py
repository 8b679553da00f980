"""What a test does to a running session (the `controller` fixture) as an experimenter and an
operator would: engage deliberately, move the virtual hand, and wait on conditions — every wait
bounded, none a claim about speed."""

from __future__ import annotations

import time

import numpy as np

NUDGE_S = 0.01  # the hand moves in steps this often
# The hand turns about the base's vertical: the wrist's last joint follows at about 1 rad/s and
# the rest of the arm barely moves, so the TCP stays well inside the workspace however long it
# goes on, and no joint nears a singularity that would make its speed a matter of luck.
TURN = (0.0, 0.0, 0.01)  # rad a nudge
STILL_RAD = 1e-6  # commands this close to where the robot is are no motion
# The pipeline's pose watchdog lets go after 100 ms without a sample; on a loaded 2-core test
# machine the virtual hand's 90 Hz thread can stall that long, and the trip (a hold like any
# other) would end the scenario under test. The watchdog is not what these sessions test.
WATCHDOG_S = 0.5


def wait(predicate, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return bool(predicate())


def open_session(watchdog_s: float = WATCHDOG_S):
    """The conftest `controller` session, started, with a pose watchdog of `watchdog_s`."""
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.motion.pipeline import PipelineSettings
    from telesim_gui.core.teleop.controller import TeleopController

    c = TeleopController(load_profile("ur3_t42", deep=False), PipelineSettings(watchdog_s=watchdog_s))
    c.start()
    return c


def engage(c) -> None:
    """A fresh engage: the device's button let go, the window's Engage, the button pressed —
    once the window shows nothing but "not engaged", as an experimenter waits for a link that is
    coming back (an edge during a hold is spent)."""
    assert wait(lambda: c.status().hold_reason in ("", "not engaged"), 10.0), c.status().hold_reason
    c.virtual.set_engage(False)
    time.sleep(0.05)
    c.set_engaged(True)
    c.virtual.set_engage(True)
    assert wait(lambda: c.status().engaged), c.status().hold_reason


def move_until(c, predicate, seconds: float, turn=TURN, leg_s: float | None = None) -> bool:
    """Turn the hand (the device's engage as it is) until `predicate()` or `seconds` pass: one
    way, or with `leg_s` back and forth in legs that long (the first half one, so the hand
    swings about where it started)."""
    start = time.monotonic()
    end, sign = start + seconds, 1.0
    turn_at = None if leg_s is None else start + leg_s / 2
    while (now := time.monotonic()) < end:
        if predicate():
            return True
        if turn_at is not None and now >= turn_at:
            sign, turn_at = -sign, turn_at + leg_s
        c.virtual.nudge(rotation=tuple(sign * v for v in turn))
        time.sleep(NUDGE_S)
    return bool(predicate())


def move(c, seconds: float, turn=TURN, leg_s: float | None = 0.5) -> None:
    """Swing the hand back and forth for `seconds`."""
    move_until(c, lambda: False, seconds, turn, leg_s)


def still(commands, q_real, atol: float = STILL_RAD) -> bool:
    """Every one of `commands` (joint vectors) is where the robot is."""
    return all(np.allclose(q, q_real, atol=atol, rtol=0.0) for q in commands)


def cycle_cap(c) -> np.ndarray:
    """How far each joint may go in one cycle at the live speed caps."""
    pl = c.pipeline
    return pl.safety.limiter.vmax * pl.profile.safety.speed_scale * pl.dt
