"""The OpenGL renderer's world loads the twin's URDF with its visual meshes as cached, decimated
OBJ copies: the same shapes (frames, scales, colours) and the same triangles drawn as from the
original files; an entry that is corrupt or whose source changed is built again, never read."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import trimesh

from telesim_gui.core.twin.bullet import p, quiet
from telesim_gui.render.gl import draw_model
from telesim_gui.render.gl.meshes import load_body_meshes

URDF = """<robot name="two">
  <material name="blue"><color rgba="0.1 0.2 0.9 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.1" rpy="0 0 0.3"/><geometry><mesh filename="{a}" scale="1 1 2"/></geometry>
      <material name="blue"/></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="arm">
    <visual><geometry><mesh filename="{b}"/></geometry></visual>
    <visual><origin xyz="0.2 0 0"/><geometry><mesh filename="{a}"/></geometry></visual>
    <visual><geometry><box size="0.05 0.05 0.05"/></geometry></visual>
    <collision><geometry><mesh filename="{b}"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
"""


@pytest.fixture
def robot(tmp_path):
    """A two-link URDF with real mesh files: a sphere fine enough to be decimated, and a box."""
    a, b = tmp_path / "ball.stl", tmp_path / "block.obj"
    trimesh.creation.icosphere(subdivisions=4, radius=0.05).export(a)
    trimesh.creation.box((0.1, 0.2, 0.3)).export(b)
    urdf = tmp_path / "two.urdf"
    urdf.write_text(URDF.format(a=a, b=b))
    return urdf


BUDGET = 2_000  # below the sphere's 5120 triangles: the copies are decimated


def _visuals(urdf):
    cid = p.connect(p.DIRECT)
    try:
        with quiet():
            body = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        return p.getVisualShapeData(body, physicsClientId=cid)
    finally:
        p.disconnect(cid)


def _meshes(data):
    files = [s[4].decode() for s in data if s[2] == p.GEOM_MESH]
    return files, load_body_meshes(files, BUDGET)


def test_the_drawn_world_has_the_twins_shapes_and_draws_the_same_triangles(robot):
    drawn = draw_model.drawing_urdf(robot, BUDGET)
    assert drawn != robot and drawn.parent.parent.name == "draw-models"
    original, copy = _visuals(robot), _visuals(drawn)
    assert len(copy) == len(original) == 4
    for a, b in zip(original, copy, strict=True):
        assert a[:4] == b[:4]  # body, link, geometry, scale
        np.testing.assert_allclose(a[5], b[5])
        np.testing.assert_allclose(a[6], b[6])
        np.testing.assert_allclose(a[7], b[7])  # colour
    copy_files = [s[4].decode() for s in copy if s[2] == p.GEOM_MESH]
    assert all(name.endswith(".obj") and str(drawn.parent) in name for name in copy_files)
    (names_a, real), (names_b, stood_in) = _meshes(original), _meshes(copy)
    assert stood_in.source_triangles == real.source_triangles == 5120 * 2 + 12
    for name_a, name_b in zip(names_a, names_b, strict=True):
        for part in ("vertices", "normals", "faces"):
            assert np.array_equal(getattr(real.meshes[name_a], part), getattr(stood_in.meshes[name_b], part))
    # The URDF is the twin's, mesh for mesh: only the visual meshes' file names differ.
    stand_ins = json.loads((drawn.parent / "manifest.json").read_text())["stand_ins"]
    text = drawn.read_text()
    for obj, source in stand_ins.items():
        text = text.replace(str(drawn.parent / obj), source)
    import xml.etree.ElementTree as ET

    assert text == ET.tostring(ET.parse(robot).getroot(), encoding="unicode")
    # PyBullet's own copy is the decimated mesh drawn, not the full one.
    sphere = trimesh.load(str(drawn.parent / "mesh000.obj"), process=False)
    assert len(sphere.faces) < 5120


def test_a_second_start_reads_the_entry_without_building_again(robot, monkeypatch):
    first = draw_model.drawing_urdf(robot, BUDGET)
    monkeypatch.setattr(draw_model, "load_body_meshes", lambda *_: pytest.fail("built again"))
    assert draw_model.drawing_urdf(robot, BUDGET) == first


@pytest.mark.parametrize("damage", ["truncated mesh", "edited urdf", "broken manifest", "missing mesh"])
def test_a_corrupt_entry_is_built_again_not_trusted(robot, damage):
    drawn = draw_model.drawing_urdf(robot, BUDGET)
    whole = {f.name: f.read_bytes() for f in drawn.parent.iterdir()}
    obj = drawn.parent / "mesh000.obj"
    if damage == "truncated mesh":
        obj.write_bytes(obj.read_bytes()[: len(whole[obj.name]) // 2])
    elif damage == "edited urdf":
        drawn.write_text(drawn.read_text().replace('scale="1 1 2"', 'scale="9 9 9"'))
    elif damage == "broken manifest":
        (drawn.parent / "manifest.json").write_text("{not json")
    else:
        obj.unlink()
    again = draw_model.drawing_urdf(robot, BUDGET)
    assert again == drawn
    assert {f.name: f.read_bytes() for f in again.parent.iterdir()} == whole


def test_an_edited_source_mesh_gives_a_new_entry(robot):
    before = draw_model.drawing_urdf(robot, BUDGET)
    block = robot.parent / "block.obj"
    trimesh.creation.box((0.4, 0.4, 0.4)).export(block)
    os.utime(block, ns=(1, 1))  # a different mtime even on a coarse clock
    after = draw_model.drawing_urdf(robot, BUDGET)
    assert after != before
    stand_ins = json.loads((after.parent / "manifest.json").read_text())["stand_ins"]
    copy = next(obj for obj, source in stand_ins.items() if source == str(block))
    assert np.allclose(np.ptp(trimesh.load(str(after.parent / copy), process=False).vertices, axis=0), 0.4)


def test_a_cache_folder_that_cannot_be_written_gives_the_twins_own_urdf(robot, monkeypatch, tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv("TELESIM_CACHE_DIR", str(blocker))
    assert draw_model.drawing_urdf(robot, BUDGET) == robot
