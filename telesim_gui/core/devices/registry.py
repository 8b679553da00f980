"""Finding drivers: the package's entry points, so another package can add a device by
declaring one (`[project.entry-points."telesim_gui.pose_sources"]` in its pyproject).

The built-in drivers are declared as entry points too (pyproject.toml). BUILTIN repeats them for
the one case where no package metadata exists — a frozen bundle — and a test keeps the two equal.
Loading a class imports its module but never its optional library (that waits for connect()),
so listing drivers cannot fail for want of roslibpy or openvr.

Every pose source is found here, the session's own too: the virtual controller and the autopilot
(SESSION_PART) are built from the session's pieces in DriverContext. The autopilot lives with
the task (core/task/, it needs the task twin) and is reached, as any plug-in, by name, so no
module of devices imports the layers above it.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Literal

from telesim_gui.core.devices.driver import Driver, DriverContext, split_scheme

Kind = Literal["source", "gripper", "output", "camera"]
GROUPS: dict[Kind, str] = {"source": "telesim_gui.pose_sources", "gripper": "telesim_gui.grippers",
                           "output": "telesim_gui.robot_outputs", "camera": "telesim_gui.cameras"}
WHAT = {"source": "pose source", "gripper": "gripper", "output": "robot output", "camera": "camera"}

BUILTIN: dict[Kind, dict[str, str]] = {
    "source": {
        "virtual": "telesim_gui.core.devices.virtual_controller:VirtualController",
        "script": "telesim_gui.core.devices.scripts.source:ScriptedSource",
        "udp": "telesim_gui.core.devices.udp.udp_source:UdpPoseSource",
        "replay": "telesim_gui.core.devices.replay_source:ReplaySource",
        "openvr": "telesim_gui.core.devices.openvr.openvr_source:OpenVRSource",
        "ros": "telesim_gui.core.devices.ros.pose_source:RosPoseSource",
        "spacemouse": "telesim_gui.core.devices.spacemouse.spacemouse_source:SpaceMouseSource",
        "autopilot": "telesim_gui.core.task.autopilot_source:AutopilotSource",
    },
    "gripper": {
        "sim": "telesim_gui.core.devices.gripper_output:SimGripper",
        "t42": "telesim_gui.core.devices.t42.gripper:T42Gripper",
        "ros": "telesim_gui.core.devices.ros.baxter_gripper:BaxterRosGripper",
    },
    "output": {
        "twin": "telesim_gui.core.devices.robot_output:SimRobotOutput",
        "ros": "telesim_gui.core.devices.ros.robot_output:RosRobotOutput",
        "ur-rtde": "telesim_gui.core.devices.ur.ur_rtde_output:UrRtdeOutput",
        "udp-robot": "telesim_gui.core.devices.udp.udp_robot_output:UdpRobotOutput",
    },
    "camera": {
        "camera": "telesim_gui.core.devices.camera.opencv_camera:OpenCVCamera",
    },
}


@dataclass(frozen=True)
class DriverEntry:
    kind: Kind
    scheme: str
    target: str  # "module:Class"
    cls: type[Driver] | None  # None if the class itself could not be loaded
    unavailable: str | None  # why it cannot be used here, or None

    @property
    def title(self) -> str:
        return self.cls.TITLE if self.cls is not None and self.cls.TITLE else self.scheme

    @property
    def session_part(self) -> bool:
        return self.cls is not None and self.cls.SESSION_PART


def _declared(kind: Kind) -> dict[str, str]:
    found = {ep.name: ep.value for ep in entry_points(group=GROUPS[kind])}
    if not found:
        return dict(BUILTIN[kind])
    # The built-ins in the order the panel lists them, then plug-ins by name.
    order = [s for s in BUILTIN[kind] if s in found] + sorted(set(found) - set(BUILTIN[kind]))
    return {scheme: found[scheme] for scheme in order}


def _load(kind: Kind, scheme: str, target: str) -> DriverEntry:
    module, _, name = target.partition(":")
    try:
        cls = getattr(importlib.import_module(module), name)
    except Exception as exc:  # noqa: BLE001 - a broken plug-in is listed as such, never fatal
        return DriverEntry(kind, scheme, target, None, f"cannot be loaded: {type(exc).__name__}: {exc}")
    if not (isinstance(cls, type) and issubclass(cls, Driver)):
        return DriverEntry(kind, scheme, target, None, f"{target} is not a driver class")
    return DriverEntry(kind, scheme, target, cls, cls.unavailable())


_cache: dict[Kind, list[DriverEntry]] = {}


def drivers(kind: Kind, refresh: bool = False, session_parts: bool = False) -> list[DriverEntry]:
    """Every declared device of `kind`, usable or not, in declaration order (the connection
    panel gives each a form); with `session_parts` also the sources that are parts of a session
    (the virtual controller, the autopilot), which the panel offers by name instead."""
    if refresh or kind not in _cache:
        _cache[kind] = [_load(kind, scheme, target) for scheme, target in _declared(kind).items()]
    return [entry for entry in _cache[kind] if session_parts or not entry.session_part]


def find(kind: Kind, spec: str) -> DriverEntry:
    scheme = split_scheme(spec)
    for entry in drivers(kind, session_parts=True):
        if entry.scheme == scheme:
            return entry
    known = ", ".join(e.scheme for e in drivers(kind))
    raise ValueError(f"'{spec}' is not a {WHAT[kind]} this build has (known: {known})")


def open_driver(kind: Kind, spec: str, context: DriverContext):
    """A driver instance for `spec`, not yet connected; ValueError with a message for people."""
    entry = find(kind, spec)
    if entry.unavailable:
        raise ValueError(f"{entry.title} is unavailable: {entry.unavailable}")
    assert entry.cls is not None
    values = entry.cls.parse_spec(spec)
    return entry.cls.create(values, context)
