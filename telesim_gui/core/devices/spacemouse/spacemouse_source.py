"""A 3Dconnexion SpaceMouse (pyspacemouse) as a pose source: a velocity device made into a pose.

The cap's six-axis deflection is a velocity command, so it is integrated into a hand pose in the
robot frame, starting at the TCP's home pose. Button 0 is the clutch: the pose moves only while it
is held, and the sample's `engage` is that button, so the pipeline's clutch and this one agree.
Button 1 toggles the gripper open/closed. The device is polled in its own thread at ~100 Hz.

Axes as pyspacemouse reports them (x right, y away from the user, z up; pitch about x, roll
about y, yaw about z) are taken as the robot base's axes: an operator facing the robot along its
+y pushes the cap the way the hand should go. Rotations are applied about the base axes at the
hand (world-frame angular velocity), as a jog on a teach pendant in base mode.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.driver import DriverContext, Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.twin.transforms import quat_multiply

POLL_HZ = 100.0
MAX_STEP_S = 0.05  # a poll later than this (a stalled thread) integrates no more than this
TRANSLATION_AXES = ("x", "y", "z")  # state fields → robot x, y, z
ROTATION_AXES = ("pitch", "roll", "yaw")  # state fields → rotation about robot x, y, z
CLUTCH_BUTTON, GRIPPER_BUTTON = 0, 1


def dead_banded(value: float, band: float) -> float:
    """0 inside ±band, then rising linearly to ±1 at full deflection: no jump at the band's edge,
    and full deflection still gives full speed."""
    value = min(max(value, -1.0), 1.0)
    if abs(value) <= band:
        return 0.0
    return math.copysign((abs(value) - band) / (1.0 - band), value)


def _axis_angle(vector: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(vector))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.array([*(vector / angle * math.sin(angle / 2)), math.cos(angle / 2)])


class SpaceMouseIntegrator:
    """Deflections in, a pose out; pure, so its arithmetic is tested without a device."""

    def __init__(self, position, orientation, dead_band: float, max_linear_speed: float,
                 max_angular_speed: float) -> None:
        self.position = np.array(position, dtype=float)
        self.orientation = np.array(orientation, dtype=float)
        self.orientation /= np.linalg.norm(self.orientation)
        self.dead_band, self.v_max, self.w_max = dead_band, max_linear_speed, max_angular_speed
        self.grip = 0.0
        self.engaged = False
        self._gripper_was_down = False

    def step(self, state, dt: float) -> None:
        """Advance by one reading `state` held for `dt` seconds."""
        buttons = list(state.buttons)
        self.engaged = len(buttons) > CLUTCH_BUTTON and bool(buttons[CLUTCH_BUTTON])
        gripper_down = len(buttons) > GRIPPER_BUTTON and bool(buttons[GRIPPER_BUTTON])
        if gripper_down and not self._gripper_was_down:
            self.grip = 0.0 if self.grip >= 0.5 else 1.0
        self._gripper_was_down = gripper_down
        if not self.engaged:
            return  # the clutch is open: the hand stays where it was let go
        dt = min(max(dt, 0.0), MAX_STEP_S)
        linear = np.array([dead_banded(float(getattr(state, a)), self.dead_band) for a in TRANSLATION_AXES])
        angular = np.array([dead_banded(float(getattr(state, a)), self.dead_band) for a in ROTATION_AXES])
        self.position = self.position + linear * self.v_max * dt
        turned = quat_multiply(_axis_angle(angular * self.w_max * dt), self.orientation)
        self.orientation = turned / np.linalg.norm(turned)


class SpaceMouseSource(PoseSource):
    SCHEME, TITLE = "spacemouse", "3Dconnexion SpaceMouse"
    REQUIRES = ("pyspacemouse",)
    INSTALL_HINT = "pip install 'telesim-gui[spacemouse]'"
    PARAMS = (
        Param("dead_band", float, 0.1, help="deflection ignored around rest, 0…0.9 of full"),
        Param("max_linear_speed", float, 0.10, help="hand speed at full deflection, m/s"),
        Param("max_angular_speed", float, 0.8, help="hand turn rate at full twist, rad/s"),
    )

    @classmethod
    def create(cls, values, context: DriverContext):
        if context.home_tcp is None:
            raise ValueError("spacemouse: the TCP's home pose is needed to start from")
        position, orientation = context.home_tcp
        return cls(position, orientation, **values)

    def __init__(self, home_position, home_orientation, dead_band: float = 0.1,
                 max_linear_speed: float = 0.10, max_angular_speed: float = 0.8,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not 0.0 <= dead_band < 0.9:
            raise ValueError(f"dead_band: {dead_band} is outside 0…0.9")
        if not (max_linear_speed > 0 and max_angular_speed > 0):
            raise ValueError("max_linear_speed and max_angular_speed must be positive")
        super().__init__("spacemouse")
        self.home = (np.array(home_position, dtype=float), np.array(home_orientation, dtype=float))
        self.dead_band = dead_band
        self.max_linear_speed = max_linear_speed
        self.max_angular_speed = max_angular_speed
        self.clock = clock  # injectable so tests integrate over known intervals
        self.integrator: SpaceMouseIntegrator | None = None
        self._mouse = None
        self._worker = DeviceThread()
        self._stop = self._worker.stopping  # what the thread waits on

    def connect(self) -> None:
        if self._worker.running:
            return
        self._reset()
        try:
            import pyspacemouse
        except Exception as exc:  # noqa: BLE001 - easyhid raises OSError/AttributeError without libhidapi
            self._fail(f"cannot load pyspacemouse: {exc} (is the hidapi library installed? {self.INSTALL_HINT})")
        try:
            opened = pyspacemouse.open()
        except Exception as exc:  # noqa: BLE001 - pyspacemouse raises a bare Exception when none is found
            self._fail(f"no SpaceMouse found: {exc}")
        if not opened:
            self._fail("no SpaceMouse found: is it plugged in, and may this user read hidraw devices?")
        self._mouse = pyspacemouse
        # A new connection starts from home: where the hand was left may not be where the twin is.
        self.integrator = SpaceMouseIntegrator(*self.home, self.dead_band, self.max_linear_speed,
                                               self.max_angular_speed)
        self._set_state("connected")
        self._worker.start(self._run, "pose spacemouse")

    def close(self) -> None:
        self._worker.stop(timeout=1.0)
        if self._mouse is not None:
            try:
                self._mouse.close()
            except Exception as exc:  # noqa: BLE001 - closing must not fail
                self._note_error(f"closing the SpaceMouse failed: {exc}")
            self._mouse = None
        with self._lock:
            failed = self._state == "error"
        if not failed:
            self._set_state("disconnected")

    def _run(self) -> None:
        mouse, integrator = self._mouse, self.integrator
        last = self.clock()
        while not self._stop.wait(1.0 / POLL_HZ):
            try:
                state = mouse.read()
            except Exception as exc:  # noqa: BLE001 - an unplugged device raises from the HID read
                self._set_state("error", f"the SpaceMouse stopped answering: {exc}")
                return
            now = self.clock()
            dt, last = now - last, now
            if state is None:  # pyspacemouse: the device is no longer open
                self._set_state("error", "the SpaceMouse was disconnected")
                return
            if not _finite(state):
                self._drop("non_finite")
                continue
            integrator.step(state, dt)
            self._publish(PoseSample(
                t=now, position=_frozen(integrator.position), orientation=_frozen(integrator.orientation),
                grip=integrator.grip, engage=integrator.engaged, valid=True, frame="robot",
                received=time.monotonic()))

    def _fail(self, message: str):
        self._set_state("error", message)
        raise RuntimeError(message)


def _finite(state) -> bool:
    try:
        return all(math.isfinite(float(getattr(state, a))) for a in TRANSLATION_AXES + ROTATION_AXES)
    except (TypeError, ValueError, AttributeError):
        return False


def _frozen(array: np.ndarray) -> np.ndarray:
    out = array.copy()
    out.flags.writeable = False  # one sample is shared by every pipeline cycle
    return out
