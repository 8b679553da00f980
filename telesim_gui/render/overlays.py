"""What the twin view draws on top of the twin: safety planes, the workspace box, the target pose,
the TCP and the real robot's reported joints.

Plain data sent to the renderer process (see scene_overlays.py for the bodies that show it).
`Overlays` changes rarely (a plane toggled, a layer switched off); `Markers` follows the
teleoperation at the control rate, so the parent merges partial updates into one of these and
the child repositions only what moved.
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]
Pose = tuple[Vec3, tuple[float, float, float, float]]  # position, quaternion (x, y, z, w)


@dataclass(frozen=True)
class PlaneOverlay:
    name: str
    point: Vec3
    normal: Vec3
    enabled: bool = True

    @classmethod
    def of(cls, plane) -> PlaneOverlay:
        """From anything with point, normal (and name, enabled), e.g. a profile's SafetyPlane."""
        return cls(str(getattr(plane, "name", "")), _vec(plane.point), _vec(plane.normal),
                   bool(getattr(plane, "enabled", True)))


@dataclass(frozen=True)
class Overlays:
    """planes / workspace None: the profile's own (the renderer loaded the same profile)."""

    planes: tuple[PlaneOverlay, ...] | None = None
    workspace: tuple[Vec3, Vec3] | None = None  # min and max corners
    show_planes: bool = True
    show_workspace: bool = True
    show_target: bool = True
    show_tcp: bool = True
    show_real_robot: bool = True

    @classmethod
    def make(cls, planes=None, workspace=None, **show: bool) -> Overlays:
        """Accepts SafetyPlane objects and an AxisAlignedBox (min / max) or a (min, max) pair."""
        if planes is not None:
            planes = tuple(PlaneOverlay.of(plane) for plane in planes)
        if workspace is not None:
            lo, hi = (workspace.min, workspace.max) if hasattr(workspace, "min") else workspace
            workspace = (_vec(lo), _vec(hi))
        return cls(planes, workspace, **show)

    def resolved(self, safety) -> Overlays:
        """With None replaced by the profile's safety planes and workspace."""
        planes = self.planes if self.planes is not None else tuple(PlaneOverlay.of(s) for s in safety.planes)
        workspace = self.workspace or (_vec(safety.workspace.min), _vec(safety.workspace.max))
        return Overlays(planes, workspace, self.show_planes, self.show_workspace, self.show_target,
                        self.show_tcp, self.show_real_robot)


@dataclass(frozen=True)
class Markers:
    """None hides a marker: no target yet, or no real robot reporting its joints."""

    target_pose: Pose | None = None
    tcp_pose: Pose | None = None
    real_joints: dict[str, float] | None = None  # joint name -> position (rad or m)


def pose(value) -> Pose | None:
    """A (position, quaternion) pair as plain floats, from numpy arrays or sequences."""
    if value is None:
        return None
    xyz, quat = value
    quat = tuple(float(v) for v in quat)
    if len(quat) != 4:
        raise ValueError(f"a pose's orientation is a quaternion (x, y, z, w), not {len(quat)} numbers")
    return _vec(xyz), quat


def _vec(v) -> Vec3:
    x, y, z = (float(c) for c in v)
    return x, y, z
