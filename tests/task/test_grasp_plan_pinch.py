"""The grasp planner centres the pinch, not the TCP, on a tilted approach (grasp_plan.py): the
T42's fingertips close `pinch_depth_m` down the approach, so tilted they pinch beside the TCP's
point, and the planner moves the TCP back by that much. The profile's depth is the twin's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.task.grasp_plan import GraspPlanner
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import quat_to_matrix
from telesim_gui.core.twin.world import TwinWorld
from tests.task.test_grasp_slip import NORMAL_S, Session


def _planner(loaded) -> GraspPlanner:
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    collision = CollisionModel(world, kin, disabled=disabled_pairs(loaded.profile, loaded.path.parent))
    return GraspPlanner(kin, loaded.profile.model.base.xyz[:2], collision)


def _with_depth(loaded, depth: float):
    gripper = loaded.profile.gripper.model_copy(update={"pinch_depth_m": depth})
    return dataclasses.replace(loaded, profile=loaded.profile.model_copy(update={"gripper": gripper}))


def _front_plan(loaded):
    task = loaded.profile.task
    cube = next(c for c in task.cubes if c.name == "front")
    centre = np.array(task.cube_position(cube))
    place = np.array([*task.target.xy, task.table.top_z + 1.5 * task.cube_size])  # on a cube already there
    planner = _planner(loaded)
    try:
        plan = planner.plan(planner.kin.home, centre, cube.yaw, place, 0.08)
    finally:
        planner.kin.world.close()
    assert plan is not None, "the UR3's front cube does not plan"
    return plan, centre, place


def _pinch_xy(waypoint, depth: float) -> np.ndarray:
    _, position, orientation = waypoint
    return (np.asarray(position) + depth * quat_to_matrix(orientation)[:, 2])[:2]


@pytest.fixture(scope="module")
def ur3():
    return load_profile("ur3_t42", deep=False)


def test_a_tilted_grasp_pinches_over_the_cubes_centre_and_sets_it_on_the_towers(ur3):
    depth = ur3.profile.gripper.pinch_depth_m
    assert depth > 0.03
    plan, centre, place = _front_plan(ur3)
    assert plan.tilt_deg >= 10.0  # out of reach pointing straight down: the case that matters
    way = {label: (label, p, q) for label, p, q in plan.waypoints}
    assert np.linalg.norm(_pinch_xy(way["grasp"], depth) - centre[:2]) < 5e-4
    assert np.linalg.norm(_pinch_xy(way["release"], depth) - place[:2]) < 5e-4
    # The TCP itself stands back from the cube by the depth's horizontal part.
    off = np.linalg.norm(np.asarray(way["grasp"][1])[:2] - centre[:2])
    assert off == pytest.approx(depth * np.sin(np.radians(plan.tilt_deg)), abs=5e-4)


def test_without_a_depth_the_tcp_goes_over_the_centre_and_the_pinch_lands_beside_it(ur3):
    plan, centre, _ = _front_plan(_with_depth(ur3, 0.0))
    assert plan.tilt_deg >= 10.0
    grasp = next(w for w in plan.waypoints if w[0] == "grasp")
    assert np.linalg.norm(np.asarray(grasp[1])[:2] - centre[:2]) < 5e-4
    depth = ur3.profile.gripper.pinch_depth_m
    assert np.linalg.norm(_pinch_xy(grasp, depth) - centre[:2]) > 0.5 * depth * np.sin(np.radians(plan.tilt_deg))


def test_the_profiles_pinch_depth_is_where_the_twins_fingers_pinch(rigs):
    rig = rigs("ur3_t42")
    s = Session(rig)
    try:
        s.pick_and_carry(rig.gripper.force_limit_pct, NORMAL_S)
        measured = s.twin.physics.grasp.pinch_depth_m
    finally:
        s.close()
    assert measured == pytest.approx(rig.gripper.pinch_depth_m, abs=0.002)


def test_a_bad_pinch_depth_is_refused_by_name():
    from pydantic import ValidationError

    from telesim_gui.core.config.gripper import Gripper

    base = load_profile("ur3_t42", deep=False).profile.gripper.model_dump()
    for bad in (-0.01, 0.5):
        with pytest.raises(ValidationError, match="pinch_depth_m"):
            Gripper.model_validate({**base, "pinch_depth_m": bad})


def test_the_blends_goal_for_a_cube_out_of_reach_pointing_down_is_tilted_with_the_pinch_centred(ur3):
    from telesim_gui.core.task.assist.targets import TaskTargets, grasp_tilts
    from telesim_gui.core.task.task_twin import TaskTwin

    layout = ur3.profile.task
    planner = _planner(ur3)
    twin = TaskTwin(ur3)
    try:
        tilts = grasp_tilts(planner, layout)
        assert tilts["front"] >= 10.0 and tilts["left"] == 0.0  # as the autopilot's plans tilt them
        targets = TaskTargets(twin, planner, 0.05, tilts)
        for name in ("front", "left"):
            position, orientation = targets.cube(name)
            pose = targets.grasp_pose(name, orientation)
            approach = quat_to_matrix(pose[1])[:, 2]
            tilt = np.degrees(np.arccos(-approach[2]))
            assert tilt == pytest.approx(tilts[name], abs=0.5)
            pinch = pose[0] + ur3.profile.gripper.pinch_depth_m * approach
            assert np.linalg.norm(pinch[:2] - position[:2]) < 5e-4
    finally:
        twin.close()
        planner.kin.world.close()
