"""The task scene in the twin: table, cubes on the triangle and the target, placed from the profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module", params=["ur3_t42", "baxter", "baxter:left"])
def world(request):
    loaded = load_profile(request.param, deep=False)
    with TwinWorld(loaded.profile, loaded.urdf_path) as w:
        yield w


def _pose(world, name):
    pos, orn = p.getBasePositionAndOrientation(world.objects[name], physicsClientId=world.cid)
    return np.array(pos), np.array(orn)


def test_cubes_rest_on_the_table_at_the_layout_positions(world):
    task = world.profile.task
    for cube in task.cubes:
        pos, _ = _pose(world, f"cube:{cube.name}")
        assert pos[:2] == pytest.approx(cube.xy, abs=1e-9)
        assert pos[2] == pytest.approx(task.table.top_z + task.cube_size / 2, abs=1e-9)
        lo, hi = p.getAABB(world.objects[f"cube:{cube.name}"], physicsClientId=world.cid)
        assert np.array(hi) - np.array(lo) == pytest.approx([task.cube_size] * 3, abs=2e-3)


def test_cubes_form_an_isosceles_triangle_at_similar_distances(world):
    xy = {c.name: np.array(c.xy) for c in world.profile.task.cubes}
    apex, left, right = xy["front"], xy["left"], xy["right"]
    assert np.linalg.norm(apex - left) == pytest.approx(np.linalg.norm(apex - right), rel=0.15)
    shoulder, _ = world.link_pose(next(k for k, v in world.link_index.items()
                                       if v == world.arm_indices[0]))
    dists = [np.linalg.norm(c - shoulder[:2]) for c in xy.values()]
    assert max(dists) / min(dists) < 1.5


def test_target_square_is_two_cm_larger_than_a_cube_and_on_the_table(world):
    task = world.profile.task
    # It has no collision shape, so no AABB: read the drawn box itself.
    (shape,) = p.getVisualShapeData(world.objects["target"], physicsClientId=world.cid)
    assert shape[2] == p.GEOM_BOX
    extents = np.array(shape[3])
    assert extents[:2] == pytest.approx([task.cube_size + 0.02] * 2, abs=1e-6)
    center, _ = _pose(world, "target")
    assert center[:2] == pytest.approx(task.target.xy, abs=1e-9)
    assert center[2] - extents[2] / 2 >= task.table.top_z - 1e-6  # painted on the top, not sunk into it
    # It is paint: nothing collides with it.
    assert p.getCollisionShapeData(world.objects["target"], -1, physicsClientId=world.cid) == ()


def test_table_matches_the_profile(world):
    table = world.profile.task.table
    lo, hi = p.getAABB(world.objects["table"], physicsClientId=world.cid)
    assert (np.array(lo) + np.array(hi)) / 2 == pytest.approx(table.center, abs=2e-3)
    assert np.array(hi) - np.array(lo) == pytest.approx(table.size, abs=5e-3)


def test_reset_cubes_puts_them_back_exactly(world):
    before = {n: _pose(world, n) for n in world.objects if n.startswith("cube:")}
    # Knock the cubes about: throw one, push another, then let physics run.
    first, second = list(before)[:2]
    p.resetBaseVelocity(world.objects[first], (0.8, -0.5, 1.5), (3, 1, 0), physicsClientId=world.cid)
    p.resetBasePositionAndOrientation(world.objects[second], (0.1, 0.1, 0.5), (0.3, 0.1, 0.2, 0.93),
                                      physicsClientId=world.cid)
    for _ in range(240):
        p.stepSimulation(physicsClientId=world.cid)
    assert not np.allclose(_pose(world, first)[0], before[first][0], atol=1e-3)
    world.reset_cubes()
    for name, (pos, orn) in before.items():
        now_pos, now_orn = _pose(world, name)
        assert now_pos == pytest.approx(pos, abs=1e-12)
        assert now_orn == pytest.approx(orn, abs=1e-12)
        lin, ang = p.getBaseVelocity(world.objects[name], physicsClientId=world.cid)
        assert np.allclose(lin, 0) and np.allclose(ang, 0)


def test_home_pose_points_the_gripper_down_above_the_table(world):
    kin = ArmKinematics(world)
    pos, quat = kin.tcp_pose(world.profile.arm.home)
    z_axis = np.array(p.getMatrixFromQuaternion(quat.tolist())).reshape(3, 3)[:, 2]
    assert pos[2] > world.profile.task.table.top_z + 0.05
    assert math.degrees(math.acos(np.clip(-z_axis[2], -1, 1))) < 15


def test_real_robot_meshes_are_loaded(world):
    """The arm is drawn from example-robot-data's meshes, not from primitives."""
    shapes = p.getVisualShapeData(world.robot, physicsClientId=world.cid)
    mesh_files = {s[4].decode() for s in shapes if s[2] == p.GEOM_MESH}
    assert any("example-robot-data" in f for f in mesh_files)


def test_only_a_drawn_world_loads_the_robots_visual_meshes():
    """Visual meshes cost 69 MB per copy of Baxter; only the renderer's world asks for them.
    PyBullet then reports the collision shapes as the visual ones."""
    loaded = load_profile("ur3_t42", deep=False)

    def mesh_files(**kw):
        with TwinWorld(loaded.profile, loaded.urdf_path, **kw) as w:
            return {s[4].decode() for s in p.getVisualShapeData(w.robot, physicsClientId=w.cid) if s[2] == p.GEOM_MESH}

    plain, drawn = mesh_files(), mesh_files(visuals=True)
    assert plain and all("/collision/" in f for f in plain)
    assert drawn and all("/visual/" in f for f in drawn)
