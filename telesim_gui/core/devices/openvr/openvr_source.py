"""A SteamVR controller or tracker read through OpenVR (pyopenvr), as TELESIM's study read its
Valve Index controller.

The device is chosen by serial number (Prop_SerialNumber_String) because device indices are
handed out in connection order and change between SteamVR sessions; the index is checked against
the serial on every poll and looked up again when the device disconnects or the index now holds
another device. Polling runs in its own thread at the headset's display rate
(Prop_DisplayFrequency_Float, 90 Hz without one), the rate SteamVR updates poses at.

The assist input (PoseSample.assist: the twin helps while it is held, docs/assistance.md) is the
A button (the Valve Index's), held, not toggled; a controller engaged with `engage=a` has none. A
tracker has no buttons, so no assist input either (the T42's glove gesture is not read).

Samples are in the "steamvr" frame (standing universe, y up, metres); the profile maps it to the
robot. A pose SteamVR does not vouch for (not valid, not Running_OK, device gone) becomes a
valid=False sample at the last good pose, so the pipeline holds instead of steering from it.
"""

from __future__ import annotations

import math
import time

import numpy as np

from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.twin.transforms import quat_from_matrix

DEFAULT_RATE_HZ = 90.0  # Vive/Index base rate, used when no headset reports its own
RESOLVE_EVERY_S = 0.5  # how often a missing device is looked for again
# Engage button name → pyopenvr's EVRButtonId constant (looked up on the module at connect).
ENGAGE_BUTTONS = {"grip": "k_EButton_Grip", "trigger": "k_EButton_SteamVR_Trigger",
                  "menu": "k_EButton_ApplicationMenu", "a": "k_EButton_A",
                  "trackpad": "k_EButton_SteamVR_Touchpad"}
ASSIST_BUTTON = "a"  # held for the twin's help; the thumb reaches it with grip and trigger held
_TRIGGER_AXIS_FALLBACK = 1  # Vive wand and Index controller both report the trigger on axis 1


class OpenVRSource(PoseSource):
    SCHEME, TITLE = "openvr", "SteamVR controller or tracker"
    REQUIRES = ("openvr",)
    INSTALL_HINT = "pip install 'telesim-gui[vr]'"
    # Defaults follow TELESIM's study with the Valve Index controller: the index-finger trigger
    # closes the gripper, so engage must be another button — the grip (squeezing the handle),
    # which the hand reaches without letting go of the trigger. Toggle rather than hold: the
    # study's participants teleoperated for ten minutes at a stretch, and holding a squeeze that
    # long while also modulating the trigger tires the hand; one squeeze starts following, the
    # next stops it.
    PARAMS = (
        Param("serial", default="", where="arg",
              help="device serial number, e.g. LHR-1234ABCD (empty: the first controller)"),
        Param("engage", default="grip", choices=tuple(ENGAGE_BUTTONS), help="the button that engages"),
        Param("engage_mode", default="toggle", choices=("hold", "toggle"),
              help="hold: engaged while pressed; toggle: each press switches"),
    )

    def __init__(self, serial: str = "", engage: str = "grip", engage_mode: str = "toggle") -> None:
        params = {p.name: p for p in self.PARAMS}
        params["engage"].convert(engage)  # ValueError naming the parameter and its choices
        params["engage_mode"].convert(engage_mode)
        super().__init__(f"openvr:{serial}" if serial else "openvr")
        self.serial = serial or ""
        self.engage = engage
        self.engage_mode = engage_mode
        self.poll_hz = DEFAULT_RATE_HZ
        self._vr = None  # the openvr module while connected
        self._system = None
        self._worker = DeviceThread()
        self._stop = self._worker.stopping  # what the thread waits on
        self._device = _Tracked()

    def connect(self) -> None:
        if self._worker.running:
            return
        self._reset()
        try:
            import openvr
        except (ImportError, OSError) as exc:  # OSError: the package is there, its DLL/.so is not
            self._fail(f"cannot load OpenVR: {exc} ({self.INSTALL_HINT})")
        try:
            system = openvr.init(openvr.VRApplication_Background)
        except Exception as exc:  # noqa: BLE001 - pyopenvr raises one class per InitError code
            self._fail(_init_message(exc))
        self._vr, self._system = openvr, system
        self.poll_hz = self._display_rate()
        self._device = _Tracked(serial=self.serial)
        self._set_state("connected")
        self._worker.start(self._run, f"pose {self.name}")

    def close(self) -> None:
        self._worker.stop(timeout=1.0)
        if self._vr is not None:
            try:
                self._vr.shutdown()
            except Exception as exc:  # noqa: BLE001 - closing must not fail; say why it was odd
                self._note_error(f"openvr.shutdown() failed: {exc}")
            self._vr = self._system = None
        with self._lock:
            failed = self._state == "error"
        if not failed:
            self._set_state("disconnected")

    # --- the poll thread ---

    def _run(self) -> None:
        vr, system = self._vr, self._system
        period = 1.0 / self.poll_hz
        next_at = time.monotonic()
        while not self._stop.is_set():
            try:
                poses = system.getDeviceToAbsoluteTrackingPose(
                    vr.TrackingUniverseStanding, 0, vr.k_unMaxTrackedDeviceCount)
                self._poll(vr, system, poses)
            except Exception as exc:  # noqa: BLE001 - SteamVR quitting, or a bug: shown, not raised
                self._set_state("error", f"reading SteamVR failed: {type(exc).__name__}: {exc}")
                return
            next_at += period
            self._stop.wait(max(0.0, next_at - time.monotonic()))
            next_at = max(next_at, time.monotonic() - period)  # after a stall, do not race to catch up

    def _poll(self, vr, system, poses) -> None:
        now = time.monotonic()
        device = self._device
        index = self._resolve(vr, system, poses, now)
        if index is None:
            self._publish_lost(now)
            return
        pose = poses[index]
        if not (pose.bDeviceIsConnected and pose.bPoseIsValid
                and pose.eTrackingResult == vr.TrackingResult_Running_OK):
            self._publish_lost(now)
            return
        converted = pose_from_matrix(pose.mDeviceToAbsoluteTracking.m)
        if converted is None:
            self._drop("non_finite")
            return
        position, orientation = converted
        grip, pressed, assist = self._controller_inputs(vr, system, index)
        if self.engage_mode == "hold":
            engaged = pressed
        else:
            if pressed and not device.was_pressed:
                device.toggled = not device.toggled
            engaged = device.toggled
        device.was_pressed = pressed
        device.last_pose = (position, orientation)
        self._publish(PoseSample(t=now, position=position, orientation=orientation, grip=grip,
                                 engage=engaged, valid=True, frame="steamvr", received=now, assist=assist))

    def _publish_lost(self, now: float) -> None:
        # Like a released clutch: after tracking returns the operator engages again, with a fresh
        # press (a button still held from before the loss must be let go first).
        self._device.toggled = False
        self._device.was_pressed = True
        if self._device.last_pose is None:
            self._drop("no_pose_yet")
            return
        position, orientation = self._device.last_pose
        self._publish(PoseSample(t=now, position=position, orientation=orientation, grip=0.0,
                                 engage=False, valid=False, frame="steamvr", received=now))

    def _resolve(self, vr, system, poses, now: float) -> int | None:
        """The device's index now, checked against its serial; None while it is not there."""
        device = self._device
        if device.index is not None:
            if poses[device.index].bDeviceIsConnected and _serial(system, vr, device.index) == device.serial:
                return device.index
            device.index = None  # gone, or the index was handed to another device
        if now < device.next_search:
            return None
        device.next_search = now + RESOLVE_EVERY_S
        for index in range(vr.k_unMaxTrackedDeviceCount):
            kind = system.getTrackedDeviceClass(index)
            if kind == vr.TrackedDeviceClass_Invalid or not poses[index].bDeviceIsConnected:
                continue
            serial = _serial(system, vr, index)
            wanted = (serial == device.serial) if device.serial else (kind == vr.TrackedDeviceClass_Controller)
            if wanted and serial:
                # "The first controller" is then kept by serial: another controller switched on
                # later must not take over the arm.
                device.index, device.serial = index, serial
                device.trigger_axis = _trigger_axis(system, vr, index)
                return index
        self._note_error(f"no {'device ' + device.serial if device.serial else 'controller'} "
                         "is connected to SteamVR")
        return None

    def _controller_inputs(self, vr, system, index: int) -> tuple[float, bool, bool]:
        """(grip, the engage button down, the assist button down)."""
        ok, state = system.getControllerState(index)
        if not ok:  # a tracker has no buttons: no grip, never engaged by itself, no assist
            return 0.0, False, False
        raw = float(state.rAxis[self._device.trigger_axis].x)
        grip = min(max(raw, 0.0), 1.0) if math.isfinite(raw) else 0.0
        pressed = int(state.ulButtonPressed)
        button = getattr(vr, ENGAGE_BUTTONS[self.engage])
        assist = self.engage != ASSIST_BUTTON and bool(pressed & (1 << getattr(vr, ENGAGE_BUTTONS[ASSIST_BUTTON])))
        return grip, bool(pressed & (1 << button)), assist

    def _display_rate(self) -> float:
        vr, system = self._vr, self._system
        try:
            hz = float(system.getFloatTrackedDeviceProperty(vr.k_unTrackedDeviceIndex_Hmd,
                                                            vr.Prop_DisplayFrequency_Float))
        except Exception:  # noqa: BLE001 - no headset (trackers only): SteamVR's base rate
            return DEFAULT_RATE_HZ
        return hz if math.isfinite(hz) and 10.0 <= hz <= 1000.0 else DEFAULT_RATE_HZ

    def _fail(self, message: str):
        self._set_state("error", message)
        raise RuntimeError(message)


class _Tracked:
    """What the poll thread knows about its device."""

    def __init__(self, serial: str = "") -> None:
        self.serial = serial
        self.index: int | None = None
        self.next_search = 0.0
        self.trigger_axis = _TRIGGER_AXIS_FALLBACK
        self.was_pressed = False
        self.toggled = False
        self.last_pose: tuple[np.ndarray, np.ndarray] | None = None


def pose_from_matrix(m) -> tuple[np.ndarray, np.ndarray] | None:
    """OpenVR's 3×4 device-to-tracking matrix → (position, quaternion x y z w), or None if it
    holds a non-finite number or is not a rotation."""
    matrix = np.array([[float(m[r][c]) for c in range(4)] for r in range(3)])
    if not np.all(np.isfinite(matrix)):
        return None
    rotation = matrix[:, :3]
    # float32 from the runtime: a rotation is orthonormal to ~1e-6; far from that it is garbage.
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-3):
        return None
    position = matrix[:, 3].copy()
    orientation = quat_from_matrix(rotation)
    for array in (position, orientation):
        array.flags.writeable = False  # one sample is shared by every pipeline cycle
    return position, orientation


def _serial(system, vr, index: int) -> str:
    try:
        value = system.getStringTrackedDeviceProperty(index, vr.Prop_SerialNumber_String)
    except Exception:  # noqa: BLE001 - TrackedProp_* errors: a device without one is not ours
        return ""
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def _trigger_axis(system, vr, index: int) -> int:
    """The controller axis SteamVR says is the trigger (Prop_Axis{n}Type_Int32)."""
    for axis in range(getattr(vr, "k_unControllerStateAxisCount", 5)):
        try:
            kind = system.getInt32TrackedDeviceProperty(index, vr.Prop_Axis0Type_Int32 + axis)
        except Exception:  # noqa: BLE001 - a tracker has no axes
            break
        if kind == vr.k_eControllerAxis_Trigger:
            return axis
    return _TRIGGER_AXIS_FALLBACK


def _init_message(exc: Exception) -> str:
    name = type(exc).__name__
    if "NoServerForBackgroundApp" in name:
        return "SteamVR is not running: start SteamVR, then connect again"
    detail = name.removeprefix("InitError_")
    text = str(exc)
    return f"SteamVR could not be opened ({detail}{': ' + text if text else ''})"
