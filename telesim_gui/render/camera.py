"""Where the twin view's camera stands, and the preset views worked out from a profile's task.

A view is an orbit around a target point (PyBullet's yaw/pitch convention: yaw 0 looks along
+y, yaw 90 along -x; pitch -90 looks straight down). Presets are framed from the profile's own
table, workspace box and robot base, so a new robot gets sensible views without extra settings.
The mouse moves a view with orbit / pan / zoom, and picks world points with pixel_to_ray and
ray_plane; all are pure functions of a view, so the twin view and the tests share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.twin.bullet import p

PRESETS = ("perspective", "birds-eye", "front", "side")
DEFAULT_PRESET = "perspective"
_MARGIN = 1.08  # a little air around the framed box
MIN_DISTANCE = 0.05  # m: closer, and the near plane would cut the gripper in half
MAX_DISTANCE = 15.0  # m: further, and a whole lab is a few pixels wide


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


def frame_points(points, yaw: float, pitch: float, fov: float, aspect: float) -> CameraView:
    """A view at this yaw/pitch as close as it can be with every point in the picture, aimed so
    they sit in its middle.

    frame_box aims at a box's centre and fits its eight corners, most of them empty air: the
    UR3's default view spent half its picture on that, and the arm came out small. Here the
    target slides until the points' projected extent is centred, and the distance shrinks
    until that extent fills the picture (a few passes: perspective makes it nonlinear).
    """
    pts = np.asarray(points, float)
    right, up, forward = _axes(yaw, pitch)
    tan_v = math.tan(math.radians(fov) / 2)
    tan_h = tan_v * aspect
    start = frame_box(pts.min(axis=0), pts.max(axis=0), yaw, pitch, fov, aspect)
    target, distance = np.asarray(start.target, float), start.distance / _MARGIN
    for _ in range(30):
        rel = pts - (target - distance * forward)
        depth = np.maximum(rel @ forward, 1e-3)
        x, y = rel @ right / (depth * tan_h), rel @ up / (depth * tan_v)  # -1..1 across the picture
        target = target + right * (x.max() + x.min()) / 2 * distance * tan_h \
            + up * (y.max() + y.min()) / 2 * distance * tan_v
        extent = max((x.max() - x.min()) / 2, (y.max() - y.min()) / 2)
        distance *= 1.0 + (extent - 1.0) * 0.7  # damped: an overshoot would put points behind
    distance = max(distance, MIN_DISTANCE) * _MARGIN
    radius = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) / 2
    return CameraView(tuple(float(c) for c in target), float(distance), float(yaw), float(pitch), fov,
                      near=max(0.01, (distance - radius) * 0.2), far=distance + radius * 4 + 1.0)


def _task_points(profile: RobotProfile) -> np.ndarray:
    """What the default views must show: the table top's corners, the cubes and the tower's
    place on it, and the robot from its base up to the top of the space its tool may reach."""
    task = profile.task
    table = task.table
    (cx, cy, _), (sx, sy, _) = table.center, table.size
    top, cube = table.top_z, task.cube_size
    points = [(cx + i * sx / 2, cy + j * sy / 2, top) for i in (-1, 1) for j in (-1, 1)]
    points += [(*c.xy, top + cube) for c in task.cubes]
    points.append((*task.target.xy, top + cube * len(task.cubes)))  # the finished tower
    bx, by, bz = profile.model.base.xyz
    reach_top = max(profile.safety.workspace.max[2], top + cube * len(task.cubes))
    points += [(bx + i * 0.15, by + j * 0.15, z) for i in (-1, 1) for j in (-1, 1) for z in (bz, reach_top)]
    return np.array(points, float)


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
    points = _task_points(profile)
    if name == "front":
        return frame_points(points, facing_robot, -15.0, 50.0, aspect)
    if name == "side":
        return frame_points(points, facing_robot + 90.0, -10.0, 50.0, aspect)
    # A 3/4 view from in front of the robot and to one side, looking down on the table.
    return frame_points(points, facing_robot + 45.0, -30.0, 60.0, aspect)


def presets(profile: RobotProfile, aspect: float = 4 / 3) -> dict[str, CameraView]:
    return {name: preset(profile, name, aspect) for name in PRESETS}


# --- moving a view ------------------------------------------------------------------------------
def orbit(view: CameraView, d_yaw: float, d_pitch: float) -> CameraView:
    """Turn about the target by these angles (degrees); target and distance stay.

    Pitch stops at straight down / straight up rather than flipping the picture over.
    """
    yaw = (view.yaw + d_yaw + 180.0) % 360.0 - 180.0
    return replace(view, yaw=yaw, pitch=min(90.0, max(-90.0, view.pitch + d_pitch)))


def pan(view: CameraView, dx_px: float, dy_px: float, image_height_px: float) -> CameraView:
    """Slide the target in the view plane so the scene at the target's depth follows the mouse
    (dx right, dy down, in pixels of an image this many pixels high)."""
    right, up, _ = _axes(view.yaw, view.pitch)
    metres_per_px = 2.0 * view.distance * math.tan(math.radians(view.fov) / 2) / image_height_px
    target = np.asarray(view.target, float) + (-dx_px * right + dy_px * up) * metres_per_px
    return replace(view, target=tuple(float(c) for c in target))


def zoom(view: CameraView, factor: float, min_distance: float = MIN_DISTANCE,
         max_distance: float = MAX_DISTANCE) -> CameraView:
    """Move towards (factor < 1) or away from the target, within [min_distance, max_distance].

    Near and far move with the camera, so zooming in does not cut into the scene and zooming
    out does not lose the floor behind the target.
    """
    if factor <= 0:
        raise ValueError(f"zoom factor must be positive, not {factor}")
    distance = min(max_distance, max(min_distance, view.distance * factor))
    near = max(0.005, view.near * distance / view.distance)
    return replace(view, distance=distance, near=near, far=view.far + distance - view.distance)


# --- picking --------------------------------------------------------------------------------
def pixel_to_ray(view: CameraView, width: int, height: int, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
    """(origin, unit direction) of the ray through pixel (x, y) of a width x height image.

    x, y are continuous image coordinates: (0, 0) the top-left corner, (width, height) the
    bottom-right one, so (width / 2, height / 2) is the centre of the picture.
    """
    v = np.array(view.view_matrix()).reshape(4, 4, order="F")
    pm = np.array(view.projection_matrix(width / height)).reshape(4, 4, order="F")
    inverse = np.linalg.inv(pm @ v)
    ndc_x, ndc_y = 2.0 * x / width - 1.0, 1.0 - 2.0 * y / height
    near, far = (inverse @ np.array([ndc_x, ndc_y, z, 1.0]) for z in (-1.0, 1.0))
    near, far = near[:3] / near[3], far[:3] / far[3]
    direction = far - near
    return near, direction / np.linalg.norm(direction)


def ray_plane(origin, direction, point, normal) -> np.ndarray | None:
    """Where the ray meets the plane, or None if it runs parallel to it or points away."""
    origin, direction = np.asarray(origin, float), np.asarray(direction, float)
    normal = np.asarray(normal, float)
    facing = direction @ normal
    if abs(facing) < 1e-9:
        return None
    t = (np.asarray(point, float) - origin) @ normal / facing
    return origin + t * direction if t >= 0 else None
