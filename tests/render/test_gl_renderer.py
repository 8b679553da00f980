"""The twin's own OpenGL renderer (render/gl): what it draws, checked against TinyRenderer.

Small images keep this fast; the silhouettes of the robot alone are compared, because the two
renderers light and colour differently but must put the robot on the same pixels.
"""

from __future__ import annotations

import contextlib
import importlib.util
import time

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.bullet import CapturedOutput, p
from telesim_gui.core.twin.world import TwinWorld
from telesim_gui.render import backend
from telesim_gui.render.camera import preset
from telesim_gui.render.gl import meshes as gl_meshes
from telesim_gui.render.gl import scene as gl_scene
from telesim_gui.render.gl.lighting import BACKGROUND
from telesim_gui.render.gl.meshes import MeshUnavailable, load_body_meshes
from telesim_gui.render.gl.scene import GLScene

W, H = 160, 120
# Silhouettes are compared larger: TinyRenderer's pixels sit half a pixel off OpenGL's, which
# at 160x120 is a fifth of the UR3's thin links.
SW, SH = 320, 240

pytestmark = pytest.mark.skipif(importlib.util.find_spec("moderngl") is None, reason="moderngl is not installed")


@pytest.fixture(scope="module")
def private_dirs(tmp_path_factory):
    # Module fixtures run before the suite's per-test folders: the mesh cache needs its own.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TELESIM_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        mp.setenv("TELESIM_CONFIG_DIR", str(tmp_path_factory.mktemp("config")))
        yield


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def twin(request, private_dirs):
    loaded = load_profile(request.param, deep=False)
    with CapturedOutput():
        world = TwinWorld(loaded.profile, loaded.urdf_path, decor=True, visuals=True)
    scene = GLScene(world.cid)
    try:
        yield loaded.profile, world, scene
    finally:
        scene.release()
        world.close()


def _matrices(profile, w=W, h=H):
    view = preset(profile, aspect=w / h)
    return view.view_matrix(), view.projection_matrix(w / h)


def _gl(scene, profile, w=W, h=H) -> np.ndarray:
    return scene.render(*_matrices(profile, w, h), w, h).astype(np.int16)


def _bodies(world) -> list[int]:
    return [p.getBodyUniqueId(i, physicsClientId=world.cid) for i in range(p.getNumBodies(physicsClientId=world.cid))]


@contextlib.contextmanager
def _only_robot(world):
    """Everything but the robot made invisible (alpha 0, which both renderers skip)."""
    saved = []
    for body in _bodies(world):
        if body != world.robot:
            for s in p.getVisualShapeData(body, physicsClientId=world.cid):
                saved.append((body, s[1], s[7]))
                p.changeVisualShape(body, s[1], rgbaColor=list(s[7][:3]) + [0.0], physicsClientId=world.cid)
    try:
        yield
    finally:
        for body, link, rgba in saved:
            p.changeVisualShape(body, link, rgbaColor=list(rgba), physicsClientId=world.cid)


def _robot_masks(profile, world, scene) -> tuple[np.ndarray, np.ndarray]:
    with _only_robot(world):
        gl = _gl(scene, profile, SW, SH)
        _, _, _, _, seg = p.getCameraImage(SW, SH, *_matrices(profile, SW, SH), renderer=p.ER_TINY_RENDERER,
                                           physicsClientId=world.cid)
    background = np.round(np.asarray(BACKGROUND) * 255)
    gl_mask = np.abs(gl[..., :3] - background).max(axis=2) > 6
    tiny_mask = np.asarray(seg).reshape(SH, SW) == world.robot
    return gl_mask, tiny_mask


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def _changed(a, b, threshold: int = 24) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > threshold


# --- what it draws -----------------------------------------------------------------------------
def test_draws_a_real_picture(twin):
    profile, _, scene = twin
    image = _gl(scene, profile)
    assert image.shape == (H, W, 3) and image.dtype == np.int16
    assert image[..., :3].std() > 10, "a uniform picture"
    assert len(np.unique(image[..., :3].reshape(-1, 3), axis=0)) > 50


def test_robot_is_where_tiny_renderer_draws_it(twin):
    profile, world, scene = twin
    gl_mask, tiny_mask = _robot_masks(profile, world, scene)
    assert tiny_mask.sum() > 100, "the camera does not see the robot"
    assert _iou(gl_mask, tiny_mask) > 0.8


def test_moving_a_joint_moves_the_robot_as_tiny_renderer_does(twin):
    profile, world, scene = twin
    before = _gl(scene, profile)
    q = np.asarray(profile.arm.home, float)
    moved = q.copy()
    moved[0] += 0.6
    moved[1] -= 0.4
    world.set_arm(moved)
    try:
        after = _gl(scene, profile)
        assert _changed(before, after).mean() > 0.005
        gl_mask, tiny_mask = _robot_masks(profile, world, scene)
        assert _iou(gl_mask, tiny_mask) > 0.8  # link frames, not centres of mass
    finally:
        world.set_arm(q)
    assert not _changed(before, _gl(scene, profile)).any()


def test_two_sizes_in_turn(twin):
    profile, _, scene = twin
    view = preset(profile, aspect=W / H)
    small = scene.render(view.view_matrix(), view.projection_matrix(2.0), 80, 40)
    full = scene.render(*_matrices(profile), W, H)
    assert small.shape == (40, 80, 3) and full.shape == (H, W, 3)


# --- bodies added later, translucency, hiding ---------------------------------------------------
@pytest.mark.parametrize("twin", ["ur3_t42"], indirect=True)
def test_a_translucent_body_added_later_is_blended_and_alpha_0_hides_it(twin):
    profile, world, scene = twin
    plain = _gl(scene, profile)
    table = profile.task.table
    top = (table.center[0], table.center[1], table.top_z + 0.05)
    half = [table.size[0] / 4, table.size[1] / 4, 0.04]
    shape = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.1, 0.2, 1.0, 0.5], physicsClientId=world.cid)
    body = p.createMultiBody(0, -1, shape, top, physicsClientId=world.cid)
    see_through = _gl(scene, profile)
    p.changeVisualShape(body, -1, rgbaColor=[0.1, 0.2, 1.0, 1.0], physicsClientId=world.cid)
    solid = _gl(scene, profile)
    p.changeVisualShape(body, -1, rgbaColor=[0.1, 0.2, 1.0, 0.0], physicsClientId=world.cid)
    hidden = _gl(scene, profile)

    region = _changed(plain, solid)
    assert region.mean() > 0.02, "the box is not in view"
    # Between the table behind and the solid box, in most of the pixels the box covers.
    between = _changed(see_through, plain, 12) & _changed(see_through, solid, 12)
    assert between[region].mean() > 0.8
    assert not _changed(hidden, plain, 2).any()


# --- the mesh cache -----------------------------------------------------------------------------
def _ur3_mesh_files() -> list[str]:
    loaded = load_profile("ur3_t42", deep=False)
    with CapturedOutput(), TwinWorld(loaded.profile, loaded.urdf_path, visuals=True) as world:
        return [s[4].decode() for s in p.getVisualShapeData(world.robot, physicsClientId=world.cid)
                if s[2] == p.GEOM_MESH]


def test_second_load_comes_from_the_cache_without_decimating(monkeypatch):
    files = _ur3_mesh_files()
    calls = []
    real = gl_meshes.decimate
    monkeypatch.setattr(gl_meshes, "decimate", lambda mesh, keep: calls.append(keep) or real(mesh, keep))
    start = time.perf_counter()
    first = load_body_meshes(files, budget=20_000)
    built = time.perf_counter() - start
    assert not first.from_cache and calls
    drawn = sum(first.meshes[f].triangles for f in files)
    assert drawn <= 21_000 < first.source_triangles

    calls.clear()
    start = time.perf_counter()
    second = load_body_meshes(files, budget=20_000)
    cached = time.perf_counter() - start
    assert second.from_cache and not calls
    assert cached < built / 3
    for f in files:
        np.testing.assert_array_equal(second.meshes[f].faces, first.meshes[f].faces)

    # Another budget is another entry.
    assert not load_body_meshes(files, budget=30_000).from_cache


def test_a_missing_or_broken_mesh_file_is_one_clear_message(tmp_path):
    with pytest.raises(MeshUnavailable, match=r"mesh file not found: .*gone\.dae"):
        load_body_meshes([str(tmp_path / "gone.dae")])
    broken = tmp_path / "broken.stl"
    broken.write_text("not a mesh")
    with pytest.raises(MeshUnavailable, match=r"broken\.stl"):
        load_body_meshes([str(broken)])


# --- choosing the renderer ----------------------------------------------------------------------
@pytest.fixture
def ur3_profile():
    return load_profile("ur3_t42", deep=False)


def test_auto_picks_the_opengl_renderer_here(ur3_profile):
    world, renderer, kind, detail = backend.build_world(ur3_profile.profile, ur3_profile.urdf_path, "auto")
    try:
        assert kind == "gl", detail
        assert isinstance(renderer, GLScene)
        assert detail.startswith("OpenGL (") and "triangles" in detail
    finally:
        if kind == "gl":
            renderer.release()
        world.close()


def test_a_mesh_it_cannot_read_falls_back_and_says_why(ur3_profile, monkeypatch):
    def unreadable(files, budget):
        raise MeshUnavailable(f"mesh file not found: {files[0]}")

    monkeypatch.setattr(gl_scene, "load_body_meshes", unreadable)
    world, _, kind, detail = backend.build_world(ur3_profile.profile, ur3_profile.urdf_path, "auto")
    world.close()
    assert kind in ("egl", "tiny")
    assert "OpenGL renderer unavailable: mesh file not found: " in detail
    with pytest.raises(RuntimeError, match="OpenGL renderer unavailable: mesh file not found"):
        backend.build_world(ur3_profile.profile, ur3_profile.urdf_path, "gl")


def test_the_profile_sets_the_triangle_budget(private_dirs):
    """The UR3's profile asks for 20 k triangles, and a profile of its own may ask for fewer."""
    from telesim_gui.core.config.profile import View

    loaded = load_profile("ur3_t42", deep=False)
    assert loaded.profile.view.triangle_budget == 20_000
    drawn, said = {}, {}
    for budget in (20_000, 6_000):
        profile = loaded.profile.model_copy(update={"view": View(triangle_budget=budget)})
        with CapturedOutput():
            world, scene, kind, detail = backend.build_world(profile, loaded.urdf_path, "gl")
        try:
            assert kind == "gl", detail
            drawn[budget], said[budget] = scene.mesh_triangles, detail
        finally:
            scene.release()
            world.close()
    assert 19_000 < drawn[20_000] <= 20_400
    assert "decimated to 20k triangles (of 69k)" in said[20_000]
    # A small budget is approached, not met: no mesh is cut below a hundredth of itself.
    assert drawn[6_000] < 0.6 * drawn[20_000]
