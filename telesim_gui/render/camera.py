"""Where the twin view's camera stands, and the preset views worked out from a profile's task.

A view is an orbit around a target point (PyBullet's yaw/pitch convention: yaw 0 looks along
+y, yaw 90 along -x; pitch -90 looks straight down). Presets are framed from the profile's own
table, workspace box and robot base, so a new robot gets sensible views without extra settings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.twin.bullet import p

PRESETS = ("perspective", "birds-eye", "front", "side")
DEFAULT_PRESET = "perspective"
_MARGIN = 1.08  # a little air around the framed box


@dataclass(frozen=True)
class CameraView:
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    distance: float = 1.5
    yaw: float = 45.0  # degrees
    pitch: float = -30.0  # degrees, negative looks down
    fov: float = 60.0  # vertical field of view, degrees
    near: float = 0.02
    far: float = 20.0

    def view_matrix(self) -> tuple[float, ...]:
        return p.computeViewMatrixFromYawPitchRoll(
            list(self.target), self.distance, self.yaw, self.pitch, 0.0, 2)

    def projection_matrix(self, aspect: float) -> tuple[float, ...]:
        return p.computeProjectionMatrixFOV(self.fov, aspect, self.near, self.far)


def yaw_looking_along(direction_xy) -> float:
    """The yaw (degrees) whose camera looks horizontally along this xy direction."""
    dx, dy = direction_xy
    return math.degrees(math.atan2(-dx, dy))


def _axes(yaw: float, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera right, up and forward in world coordinates, for this yaw and pitch."""
    view = np.array(p.computeViewMatrixFromYawPitchRoll([0, 0, 0], 1.0, yaw, pitch, 0.0, 2))
    rot = view.reshape(4, 4, order="F")[:3, :3]  # rows: right, up, backward
    return rot[0], rot[1], -rot[2]


def frame_box(lo, hi, yaw: float, pitch: float, fov: float, aspect: float) -> CameraView:
    """A view at this yaw/pitch aimed at the box's centre, just far enough to see all of it."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre = (lo + hi) / 2
    right, up, forward = _axes(yaw, pitch)
    tan_v = math.tan(math.radians(fov) / 2)
    tan_h = tan_v * aspect
    distance = 0.1
    for corner in np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T:
        rel = corner - centre
        # A corner at depth `distance + rel·forward` fits if its offsets are inside the frustum.
        depth = rel @ forward
        distance = max(distance, abs(rel @ right) / tan_h - depth, abs(rel @ up) / tan_v - depth)
    distance *= _MARGIN
    radius = float(np.linalg.norm(hi - lo)) / 2
    return CameraView(tuple(float(c) for c in centre), float(distance), float(yaw), float(pitch),
                      fov, near=max(0.01, (distance - radius) * 0.2), far=distance + radius * 4 + 1.0)


def _scene_box(profile: RobotProfile) -> tuple[np.ndarray, np.ndarray]:
    """Table, the workspace the arm may reach and the robot's base: what a whole-scene view shows."""
    table = profile.task.table
    half = np.asarray(table.size) / 2
    base = np.asarray(profile.model.base.xyz, float)
    ws = profile.safety.workspace
    lo = np.minimum.reduce([np.asarray(table.center) - half, np.asarray(ws.min), base - 0.15])
    hi = np.maximum.reduce([np.asarray(table.center) + half, np.asarray(ws.max), base + 0.15])
    return lo, hi


def _towards_table(profile: RobotProfile) -> np.ndarray:
    """The world axis nearest to the way from the robot's base to the table's centre.

    Snapped to an axis because the table is axis-aligned: views square to it read better than
    ones a few degrees off (Baxter's table is 4 degrees off its base's line of sight).
    """
    dx, dy = np.asarray(profile.task.table.center[:2]) - np.asarray(profile.model.base.xyz[:2])
    if abs(dx) < 1e-6 and abs(dy) < 1e-6:
        return np.array([1.0, 0.0])
    return np.array([math.copysign(1.0, dx), 0.0]) if abs(dx) >= abs(dy) else np.array([0.0, math.copysign(1.0, dy)])


def preset(profile: RobotProfile, name: str = DEFAULT_PRESET, aspect: float = 4 / 3) -> CameraView:
    if name not in PRESETS:
        raise ValueError(f"unknown camera preset '{name}' (use one of {', '.join(PRESETS)})")
    d = _towards_table(profile)
    facing_robot = yaw_looking_along(-d)  # standing across the table, looking back at the robot
    if name == "birds-eye":
        # Straight down over the table with the robot at the bottom edge, as in the TELESIM study.
        table = profile.task.table
        half = np.asarray(table.size) / 2
        lo, hi = np.asarray(table.center) - half, np.asarray(table.center) + half
        hi[2] = table.top_z + profile.task.cube_size
        return frame_box(lo, hi, yaw_looking_along(d), -90.0, 50.0, aspect)
    lo, hi = _scene_box(profile)
    if name == "front":
        return frame_box(lo, hi, facing_robot, -15.0, 50.0, aspect)
    if name == "side":
        return frame_box(lo, hi, facing_robot + 90.0, -10.0, 50.0, aspect)
    # A 3/4 view from in front of the robot and to one side, looking down on the table.
    return frame_box(lo, hi, facing_robot + 45.0, -30.0, 60.0, aspect)


def presets(profile: RobotProfile, aspect: float = 4 / 3) -> dict[str, CameraView]:
    return {name: preset(profile, name, aspect) for name in PRESETS}
