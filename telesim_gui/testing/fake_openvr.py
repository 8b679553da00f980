"""A stand-in for pyopenvr (`import openvr`) — SteamVR, a headset and Lighthouse-tracked
controllers cannot run here.

It follows pyopenvr 1.26 (the OpenVR 1.26 SDK bindings, cmbruns/pyopenvr), only what the
driver uses: the constants with their OpenVR values; init(applicationType) returning the
IVRSystem and raising `error_code.InitError_*` when it fails (InitError_Init_NoServerForBackgroundApp
when SteamVR is not running and the application is a background one); shutdown(); the IVRSystem
methods getDeviceToAbsoluteTrackingPose(origin, predictedSecondsToPhotonsFromNow, count) (an int
count makes it return a new array of TrackedDevicePose_t), getTrackedDeviceClass,
getStringTrackedDeviceProperty (str; raises error_code.TrackedProp_* on failure),
getFloatTrackedDeviceProperty, getInt32TrackedDeviceProperty and getControllerState(index) →
(bool, VRControllerState_t). The structures are ctypes structures with the SDK's fields, so a pose
matrix holds float32 as the real one does; HmdMatrix34_t is indexable [row][col] like its `m`.

`ButtonMaskFromId` is openvr.h's inline helper (1 << id); it is here for building test masks —
the driver shifts bits itself, not relying on pyopenvr exporting it.

`FakeSteamVR` is the simulated room: devices by index with serial, class, pose, tracking
state, trigger and buttons; tests change them while the driver polls.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib.machinery
import sys
import threading
import types
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from telesim_gui.testing.modules import patched_modules

VRApplication_Other, VRApplication_Scene, VRApplication_Overlay, VRApplication_Background = 0, 1, 2, 3
TrackingUniverseSeated, TrackingUniverseStanding, TrackingUniverseRawAndUncalibrated = 0, 1, 2
k_unMaxTrackedDeviceCount = 64
k_unTrackedDeviceIndex_Hmd = 0
k_unControllerStateAxisCount = 5
TrackedDeviceClass_Invalid, TrackedDeviceClass_HMD, TrackedDeviceClass_Controller = 0, 1, 2
TrackedDeviceClass_GenericTracker, TrackedDeviceClass_TrackingReference = 3, 4
Prop_SerialNumber_String = 1002
Prop_DisplayFrequency_Float = 2002
Prop_Axis0Type_Int32 = 3002
k_eControllerAxis_None, k_eControllerAxis_TrackPad, k_eControllerAxis_Joystick = 0, 1, 2
k_eControllerAxis_Trigger = 3
TrackingResult_Uninitialized = 1
TrackingResult_Calibrating_InProgress, TrackingResult_Calibrating_OutOfRange = 100, 101
TrackingResult_Running_OK, TrackingResult_Running_OutOfRange = 200, 201
TrackingResult_Fallback_RotationOnly = 300
k_EButton_System, k_EButton_ApplicationMenu, k_EButton_Grip, k_EButton_A = 0, 1, 2, 7
k_EButton_Axis0, k_EButton_Axis1 = 32, 33
k_EButton_SteamVR_Touchpad, k_EButton_SteamVR_Trigger = 32, 33


def ButtonMaskFromId(button_id: int) -> int:  # noqa: N802 - the SDK's name
    return 1 << button_id


class HmdMatrix34_t(ctypes.Structure):  # noqa: N801 - the SDK's names, as pyopenvr keeps them
    _fields_ = [("m", (ctypes.c_float * 4) * 3)]

    def __getitem__(self, row):
        return self.m[row]


class HmdVector3_t(ctypes.Structure):  # noqa: N801
    _fields_ = [("v", ctypes.c_float * 3)]


class TrackedDevicePose_t(ctypes.Structure):  # noqa: N801
    _fields_ = [
        ("mDeviceToAbsoluteTracking", HmdMatrix34_t),
        ("vVelocity", HmdVector3_t),
        ("vAngularVelocity", HmdVector3_t),
        ("eTrackingResult", ctypes.c_int),
        ("bPoseIsValid", ctypes.c_bool),
        ("bDeviceIsConnected", ctypes.c_bool),
    ]


class VRControllerAxis_t(ctypes.Structure):  # noqa: N801
    _fields_ = [("x", ctypes.c_float), ("y", ctypes.c_float)]


class VRControllerState_t(ctypes.Structure):  # noqa: N801
    _fields_ = [
        ("unPacketNum", ctypes.c_uint32),
        ("ulButtonPressed", ctypes.c_uint64),
        ("ulButtonTouched", ctypes.c_uint64),
        ("rAxis", VRControllerAxis_t * k_unControllerStateAxisCount),
    ]


def _error_module() -> types.ModuleType:
    """openvr.error_code: the exception classes pyopenvr raises (a subset)."""
    module = types.ModuleType("openvr.error_code")

    class OpenVRError(Exception):
        pass

    class ErrorCode(OpenVRError):
        def __init__(self, error_value=0, message=""):
            super().__init__(message)
            self.error_value = error_value

    module.OpenVRError, module.ErrorCode = OpenVRError, ErrorCode
    families = {"InitError": ("Init_NoServerForBackgroundApp", "Init_HmdNotFound", "Init_InstallationNotFound"),
                "TrackedPropertyError": ("InvalidDevice", "UnknownProperty", "ValueNotProvidedByDevice")}
    for family, members in families.items():
        base = type(family, (ErrorCode,), {})
        setattr(module, family, base)
        prefix = "InitError_" if family == "InitError" else "TrackedProp_"
        for member in members:
            setattr(module, prefix + member, type(prefix + member, (base,), {}))
    return module


error_code = _error_module()


@dataclass
class FakeDevice:
    serial: str
    device_class: int = TrackedDeviceClass_Controller
    matrix: np.ndarray = field(default_factory=lambda: np.hstack([np.eye(3), [[0.0], [1.0], [0.0]]]))
    connected: bool = True
    valid: bool = True
    result: int = TrackingResult_Running_OK
    trigger: float = 0.0
    pressed: int = 0  # ulButtonPressed bitmask
    axis_types: tuple[int, ...] = (k_eControllerAxis_TrackPad, k_eControllerAxis_Trigger, 0, 0, 0)
    display_hz: float | None = None  # an HMD's Prop_DisplayFrequency_Float


class FakeSteamVR:
    """The simulated SteamVR session; `install()` puts its `openvr` module in sys.modules."""

    def __init__(self) -> None:
        self.devices: dict[int, FakeDevice] = {}
        self.lock = threading.Lock()
        self.init_error: Exception | None = None
        self.calls: list[tuple] = []  # (name, *args), in order
        self.running = False

    def press(self, index: int, button_id: int, down: bool = True) -> None:
        with self.lock:
            mask = 1 << button_id
            device = self.devices[index]
            device.pressed = device.pressed | mask if down else device.pressed & ~mask

    def count(self, name: str) -> int:
        with self.lock:
            return sum(1 for c in self.calls if c[0] == name)

    def module(self) -> types.ModuleType:
        vr = types.ModuleType("openvr", "stand-in for pyopenvr")
        for name, value in vars(sys.modules[__name__]).items():
            if name[:2] in ("k_", "VR", "Tr", "Pr", "Hm", "Bu") or name == "error_code":
                setattr(vr, name, value)
        vr.__spec__ = importlib.machinery.ModuleSpec("openvr", None)  # for importlib.util.find_spec
        room = self

        def init(applicationType, pStartupInfo=None):  # noqa: N803
            with room.lock:
                room.calls.append(("init", applicationType))
                if room.init_error is not None:
                    raise room.init_error
                room.running = True
            return FakeIVRSystem(room)

        def shutdown():
            with room.lock:
                room.calls.append(("shutdown",))
                room.running = False

        vr.init, vr.shutdown, vr.IVRSystem = init, shutdown, FakeIVRSystem
        return vr



class FakeIVRSystem:
    """pyopenvr's IVRSystem, answering from a FakeSteamVR self.room."""

    def __init__(self, room: FakeSteamVR) -> None:
        self.room = room

    def getDeviceToAbsoluteTrackingPose(self, eOrigin, fPredictedSecondsToPhotonsFromNow, count):  # noqa: N802,N803
        with self.room.lock:
            self.room.calls.append(("getDeviceToAbsoluteTrackingPose", eOrigin,
                               fPredictedSecondsToPhotonsFromNow, count))
            poses = (TrackedDevicePose_t * count)()
            for index, device in self.room.devices.items():
                if index >= count:
                    continue
                pose = poses[index]
                pose.bDeviceIsConnected = device.connected
                pose.bPoseIsValid = device.connected and device.valid
                pose.eTrackingResult = device.result if device.connected else TrackingResult_Uninitialized
                for r in range(3):
                    for c in range(4):
                        pose.mDeviceToAbsoluteTracking.m[r][c] = device.matrix[r][c]
            return poses

    def getTrackedDeviceClass(self, index):  # noqa: N802
        with self.room.lock:
            device = self.room.devices.get(index)
            return TrackedDeviceClass_Invalid if device is None else device.device_class

    def _device(self, index):
        device = self.room.devices.get(index)
        if device is None:
            raise error_code.TrackedProp_InvalidDevice(5, "")
        return device

    def getStringTrackedDeviceProperty(self, index, prop):  # noqa: N802
        with self.room.lock:
            device = self._device(index)
            if prop != Prop_SerialNumber_String:
                raise error_code.TrackedProp_UnknownProperty(4, "")
            return device.serial

    def getFloatTrackedDeviceProperty(self, index, prop):  # noqa: N802
        with self.room.lock:
            device = self._device(index)
            if prop != Prop_DisplayFrequency_Float or device.display_hz is None:
                raise error_code.TrackedProp_ValueNotProvidedByDevice(7, "")
            return device.display_hz

    def getInt32TrackedDeviceProperty(self, index, prop):  # noqa: N802
        with self.room.lock:
            device = self._device(index)
            axis = prop - Prop_Axis0Type_Int32
            if not 0 <= axis < k_unControllerStateAxisCount:
                raise error_code.TrackedProp_UnknownProperty(4, "")
            return device.axis_types[axis]

    def getControllerState(self, unControllerDeviceIndex):  # noqa: N802,N803
        state = VRControllerState_t()
        with self.room.lock:
            device = self.room.devices.get(unControllerDeviceIndex)
            if device is None or not device.connected or device.device_class != TrackedDeviceClass_Controller:
                return False, state
            state.ulButtonPressed = device.pressed
            for axis, kind in enumerate(device.axis_types):
                if kind == k_eControllerAxis_Trigger:
                    state.rAxis[axis].x = device.trigger
            return True, state


def install(monkeypatch, room: FakeSteamVR) -> None:
    monkeypatch.setitem(sys.modules, "openvr", room.module())
    monkeypatch.setitem(sys.modules, "openvr.error_code", error_code)


@contextlib.contextmanager
def installed(room: FakeSteamVR) -> Iterator[FakeSteamVR]:
    """`install` for the length of a `with`, outside pytest's monkeypatch."""
    with patched_modules({"openvr": room.module(), "openvr.error_code": error_code}):
        yield room
