"""Opaque shapes fixed together and alike in colour are drawn as one merged vertex array
(render/gl/batches.py): the picture stays the same, the draw calls do not."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from telesim_gui.core.twin.bullet import p
from telesim_gui.render.gl import batches
from telesim_gui.render.gl.batches import ShapeBatches, merged_mesh
from telesim_gui.render.gl.lighting import BACKGROUND
from telesim_gui.render.gl.meshes import TriangleMesh
from telesim_gui.render.visual_body import Part, VisualBody

pytestmark = pytest.mark.skipif(importlib.util.find_spec("moderngl") is None, reason="moderngl is not installed")

W, H = 200, 150
RED, GREEN = (0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.2, 1.0)


def _quad() -> TriangleMesh:
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    normals = np.array([[0, 0, 1]] * 3, np.float32)
    return TriangleMesh(vertices, normals, np.array([[0, 1, 2]], np.uint32))


def test_merged_mesh_moves_each_part_by_its_frame_and_keeps_faces_apart():
    turn = np.eye(4)
    turn[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 degrees about z
    turn[:3, 3] = [5, 0, 0]
    merged = merged_mesh([(_quad(), np.eye(4)), (_quad(), turn)])
    assert merged.vertices.shape == (6, 3) and merged.faces.tolist() == [[0, 1, 2], [3, 4, 5]]
    np.testing.assert_allclose(merged.vertices[4], [5, 1, 0], atol=1e-6)  # (1, 0, 0) turned, moved
    np.testing.assert_allclose(np.linalg.norm(merged.normals, axis=1), 1.0, atol=1e-6)


def test_batches_are_built_once_and_released_when_dropped(monkeypatch):
    built, released = [], []
    store = ShapeBatches(lambda mesh: built.append(mesh) or len(built), released.append)
    parts = [(0, _quad(), np.eye(4)), (1, _quad(), np.eye(4))]
    first = store.array(7, -1, RED, parts)
    assert store.array(7, -1, RED, parts) == first and len(built) == 1
    store.array(7, -1, GREEN, parts)  # a colour change is a batch of its own
    assert len(built) == 2
    store.forget(7)
    assert sorted(released) == [1, 2] and len(store) == 0
    monkeypatch.setattr(batches, "MAX_BATCHES", 2)
    for body in range(3):
        store.array(body, -1, RED, parts)
    assert len(store) == 2 and released[-1] == 3  # the oldest gave way, freed


@pytest.fixture
def scene():
    from telesim_gui.render.gl.scene import GLScene

    cid = p.connect(p.DIRECT)
    gl = None
    try:
        gl = GLScene(cid)
        yield cid, gl
    finally:
        if gl is not None:
            gl.release()
        p.disconnect(cid)


def _bars(colour) -> list[Part]:
    # A fence of 12 posts, one body: each post a part on a fixed link, as the overlays' lines are.
    return [Part("box", (0.01, 0.01, 0.08), colour, (-0.3 + 0.055 * k, 0.0, 0.0)) for k in range(12)]


def _draw(cid, gl) -> np.ndarray:
    view = p.computeViewMatrix([0, -1.2, 0.3], [0, 0, 0], [0, 0, 1])
    projection = p.computeProjectionMatrixFOV(50, W / H, 0.05, 10)
    return gl.render(view, projection, W, H)


def _covered(image: np.ndarray) -> np.ndarray:
    return np.any(np.abs(image.astype(int) - np.round(np.array(BACKGROUND) * 255)) > 8, axis=2)


def test_a_fence_of_parts_is_one_draw_and_the_same_picture(scene, monkeypatch):
    cid, gl = scene
    fence = VisualBody(cid, _bars(RED))
    fence.place((0.0, 0.0, 0.0))
    merged_items = [item for item in gl._draw_list() if item[1] == RED]
    merged = _draw(cid, gl)
    assert len(merged_items) == 1, "12 posts of one colour, fixed together, should be one draw"
    # The same scene drawn part by part (no shape moved to the base): the picture it always was.
    monkeypatch.setattr(type(gl), "_move_fixed_to_base", lambda self, body: None)
    gl._add_body(fence.body, p.getVisualShapeData(fence.body, physicsClientId=cid))
    single_items = [item for item in gl._draw_list() if item[1] == RED]
    single = _draw(cid, gl)
    assert len(single_items) == 12
    covered, expected = _covered(merged), _covered(single)
    assert expected.sum() > 500, "the fence should fill part of the picture"
    assert (covered != expected).sum() <= 0.02 * expected.sum()


def test_a_part_that_changes_colour_shows_it(scene):
    cid, gl = scene
    fence = VisualBody(cid, _bars(RED))
    fence.place((0.0, 0.0, 0.0))
    _draw(cid, gl)
    p.changeVisualShape(fence.body, 3, rgbaColor=GREEN, physicsClientId=cid)  # link 3: the 5th post
    image = _draw(cid, gl).astype(int)
    green = image[..., 1] > image[..., 0] + 60
    red = image[..., 0] > image[..., 1] + 60
    # One post of twelve turned green; the other eleven stay red.
    assert green.sum() > 20 and red.sum() > 5 * green.sum()
