"""Camera presets are framed from the profile: the table is in view, and each preset looks its way."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.render.camera import PRESETS, CameraView, preset, presets, yaw_looking_along


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def profile(request, tmp_path_factory):
    # Module-scoped, so the suite's per-test user folders are not set up yet: use our own.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TELESIM_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        mp.setenv("TELESIM_CONFIG_DIR", str(tmp_path_factory.mktemp("config")))
        yield load_profile(request.param, deep=False).profile


def _project(view: CameraView, point, aspect=4 / 3) -> np.ndarray:
    """Normalised device coordinates of a world point (x, y in -1..1 when on screen)."""
    v = np.array(view.view_matrix()).reshape(4, 4, order="F")
    pm = np.array(view.projection_matrix(aspect)).reshape(4, 4, order="F")
    clip = pm @ v @ np.append(np.asarray(point, float), 1.0)
    assert clip[3] > 0, "point is behind the camera"
    return clip[:3] / clip[3]


def _table_corners(profile):
    t = profile.task.table
    (cx, cy, _), (sx, sy, _) = t.center, t.size
    return [(cx + i * sx / 2, cy + j * sy / 2, t.top_z) for i in (-1, 1) for j in (-1, 1)]


def _forward(view: CameraView) -> np.ndarray:
    v = np.array(view.view_matrix()).reshape(4, 4, order="F")
    return -v[2, :3]


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_shows_the_whole_table(profile, name):
    view = preset(profile, name)
    for corner in _table_corners(profile):
        ndc = _project(view, corner)
        assert abs(ndc[0]) <= 1 and abs(ndc[1]) <= 1, f"{name}: table corner {corner} off screen"
        assert -1 <= ndc[2] <= 1, f"{name}: table corner outside near/far"


def test_birds_eye_looks_straight_down_with_the_robot_at_the_bottom(profile):
    view = preset(profile, "birds-eye")
    assert np.allclose(_forward(view), (0, 0, -1), atol=1e-6)
    base = _project(view, profile.model.base.xyz)
    table = _project(view, profile.task.table.center)
    assert base[1] < table[1]  # lower on screen than the table's centre


def test_birds_eye_fills_the_picture_with_the_table(profile):
    corners = np.array([_project(preset(profile, "birds-eye"), c)[:2] for c in _table_corners(profile)])
    extent = corners.max(axis=0) - corners.min(axis=0)
    assert extent.max() > 1.6  # of 2.0: the table spans most of one side of the image


def test_front_faces_the_robot_and_side_is_square_to_it(profile):
    front, side = _forward(preset(profile, "front")), _forward(preset(profile, "side"))
    base = np.asarray(profile.model.base.xyz[:2])
    towards_robot = base - np.asarray(profile.task.table.center[:2])
    assert front[:2] @ towards_robot > 0
    assert abs(side[:2] @ front[:2]) < 1e-6


def test_presets_differ_from_each_other(profile):
    views = presets(profile)
    assert list(views) == list(PRESETS)
    for a, b in itertools.combinations(views.values(), 2):
        assert not np.allclose(a.view_matrix(), b.view_matrix())


def test_unknown_preset_is_refused(profile):
    with pytest.raises(ValueError, match="unknown camera preset 'top'"):
        preset(profile, "top")


@pytest.mark.parametrize("direction, yaw", [((0, 1), 0), ((-1, 0), 90), ((0, -1), 180), ((1, 0), -90)])
def test_yaw_convention_matches_pybullet(direction, yaw):
    view = CameraView(yaw=yaw_looking_along(direction), pitch=-1e-3)
    assert np.allclose(_forward(view)[:2], direction, atol=1e-4)
    assert yaw_looking_along(direction) % 360 == pytest.approx(yaw % 360)
