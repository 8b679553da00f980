"""Moving the twin view's camera with the mouse, and picking world points from pixels."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.render.camera import (
    MAX_DISTANCE,
    MIN_DISTANCE,
    CameraView,
    orbit,
    pan,
    pixel_to_ray,
    ray_plane,
    zoom,
)

W, H = 320, 240
VIEWS = [
    CameraView((0.1, 0.25, -0.04), 1.4, 45.0, -30.0),
    CameraView((0.0, 0.3, 0.1), 0.8, -120.0, -10.0, fov=50.0),
    CameraView((0.5, 0.0, -0.2), 2.0, 90.0, -90.0, fov=50.0),  # bird's-eye
]


def _matrices(view: CameraView):
    v = np.array(view.view_matrix()).reshape(4, 4, order="F")
    pm = np.array(view.projection_matrix(W / H)).reshape(4, 4, order="F")
    return v, pm


def _eye(view: CameraView) -> np.ndarray:
    v, _ = _matrices(view)
    return -v[:3, :3].T @ v[:3, 3]


def _forward(view: CameraView) -> np.ndarray:
    return -_matrices(view)[0][2, :3]


def _pixel(view: CameraView, point) -> np.ndarray:
    """Continuous image coordinates (x right, y down) of a world point."""
    v, pm = _matrices(view)
    clip = pm @ v @ np.append(np.asarray(point, float), 1.0)
    ndc = clip[:3] / clip[3]
    return np.array([(ndc[0] + 1) / 2 * W, (1 - ndc[1]) / 2 * H])


@pytest.mark.parametrize("view", VIEWS)
@pytest.mark.parametrize("d_yaw, d_pitch", [(30, 0), (-75, 20), (200, -15)])
def test_orbit_turns_about_the_target_at_the_same_distance(view, d_yaw, d_pitch):
    moved = orbit(view, d_yaw, d_pitch)
    assert moved.target == view.target and moved.distance == view.distance
    assert np.linalg.norm(_eye(moved) - view.target) == pytest.approx(view.distance, rel=1e-6)
    assert not np.allclose(moved.view_matrix(), view.view_matrix(), atol=1e-4)
    assert -180 <= moved.yaw < 180


def test_orbit_stops_at_straight_down_and_straight_up():
    view = CameraView(pitch=-80.0)
    assert orbit(view, 0, -40).pitch == -90.0
    assert orbit(view, 0, 400).pitch == 90.0
    assert np.allclose(_forward(orbit(view, 0, -40)), (0, 0, -1), atol=1e-6)


@pytest.mark.parametrize("view", VIEWS)
@pytest.mark.parametrize("dx, dy", [(40, 0), (0, -25), (-30, 55)])
def test_pan_moves_the_target_across_the_view_and_the_scene_follows_the_mouse(view, dx, dy):
    moved = pan(view, dx, dy, H)
    shift = np.subtract(moved.target, view.target)
    assert np.linalg.norm(shift) > 1e-3
    # In the view plane (PyBullet's matrices are float32: 1e-6 is its rounding, not a tilt).
    assert shift @ _forward(view) == pytest.approx(0.0, abs=1e-6)
    assert (moved.distance, moved.yaw, moved.pitch) == (view.distance, view.yaw, view.pitch)
    # What was at the centre (the old target) is now where the mouse went.
    assert _pixel(moved, view.target) == pytest.approx((W / 2 + dx, H / 2 + dy), abs=1e-3)


def test_zoom_scales_the_distance_within_its_limits():
    view = CameraView(distance=2.0, near=0.2, far=8.0)
    closer = zoom(view, 0.5)
    assert closer.distance == pytest.approx(1.0)
    assert closer.target == view.target and (closer.yaw, closer.pitch) == (view.yaw, view.pitch)
    assert closer.near == pytest.approx(0.1) and closer.far == pytest.approx(7.0)
    assert zoom(view, 1e-6).distance == MIN_DISTANCE
    assert zoom(view, 1e6).distance == MAX_DISTANCE
    assert zoom(view, 1e6).far > MAX_DISTANCE  # the target stays inside the far plane
    with pytest.raises(ValueError, match="positive"):
        zoom(view, 0.0)


@pytest.mark.parametrize("view", VIEWS)
def test_ray_through_the_image_centre_hits_the_target(view):
    origin, direction = pixel_to_ray(view, W, H, W / 2, H / 2)
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    assert direction == pytest.approx(_forward(view), abs=1e-6)
    hit = ray_plane(origin, direction, view.target, (0, 0, 1))
    assert hit == pytest.approx(view.target, abs=1e-6)


@pytest.mark.parametrize("view", VIEWS)
def test_ray_through_a_points_pixel_passes_through_the_point(view):
    point = np.add(view.target, (0.12, -0.07, 0.0))
    origin, direction = pixel_to_ray(view, W, H, *_pixel(view, point))
    hit = ray_plane(origin, direction, point, (0, 0, 1))
    assert hit == pytest.approx(point, abs=1e-6)


def test_ray_plane_misses_parallel_and_behind():
    assert ray_plane((0, 0, 1), (1, 0, 0), (0, 0, 0), (0, 0, 1)) is None
    assert ray_plane((0, 0, 1), (0, 0, 1), (0, 0, 0), (0, 0, 1)) is None
    assert ray_plane((0, 0, 1), (0, 0, -1), (0, 0, 0), (0, 0, 1)) == pytest.approx((0, 0, 0))
