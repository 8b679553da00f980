"""The link frames worked out in floats from the URDF (link_frames.py) are PyBullet's own, on every
built-in robot profile: to 1e-9 against the doubles PyBullet computes with, and within its report's
rounding against getLinkState. The IK, the collision check's boxes and the TCP stand on them."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core import paths
from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.link_frames import LinkFrames, quaternion
from telesim_gui.core.twin.transforms import quat_to_matrix
from telesim_gui.core.twin.world import TwinWorld
from tests.support.twin_world import profile_world

PROFILES = sorted(path.stem for path in paths.BUILTIN_ROBOTS_DIR.glob("*.yaml"))
REPORT_ROUNDING = 2e-6  # getLinkState's frames are off by up to ~9e-7 (orientation) on Baxter


@pytest.fixture(scope="module", params=PROFILES)
def world(request):
    yield from profile_world(request.param)


def _configurations(world, count: int, seed: int):
    """(arm values, gripper command, the gripper's joint values) at random, the world set there."""
    rng = np.random.default_rng(seed)
    arm, g = world.profile.arm, world.profile.gripper
    for _ in range(count):
        q = rng.uniform([j.lower for j in arm.joints], [j.upper for j in arm.joints])
        command = float(rng.uniform(g.command_min, g.command_max))
        world.set_arm_and_gripper(q, command)
        yield q, command, [v[0] for v in world._gripper_values(command)]


def test_every_link_frame_is_pybullets_own_to_1e_9(world):
    """PyBullet's calculateJacobian works on the doubles it holds: for a point fixed to a link, each
    joint above the link gives its axis zⱼ (angular) and zⱼ × (point − oⱼ) (linear), 0 otherwise.
    Asked for the link's origin and the tips of its three unit axes, it pins down each joint's
    axis and origin and each link's origin and rotation (its report, getLinkState, is rounded)."""
    n = p.getNumJoints(world.robot, physicsClientId=world.cid)
    frames = LinkFrames(world, range(n))
    tree = frames.tree
    dofs = [world.joint_index[name] for name in world.movable]
    worst = 0.0
    for q, _, grip in _configurations(world, 8, 3):
        slots = frames.slots(q.tolist(), grip)
        values = [s[0] for s in p.getJointStates(world.robot, dofs, physicsClientId=world.cid)]
        zeros = [0.0] * len(dofs)
        for link in range(n):
            f = frames.link_frame(slots, link)
            rotation, origin = np.array(f[:9]).reshape(3, 3), np.array(f[9:])
            # PyBullet reads the point from the link frame's origin along its inertial frame's axes.
            inertial = quat_to_matrix(p.getDynamicsInfo(world.robot, link, physicsClientId=world.cid)[4])
            above = set(tree.ancestors([tree.link[link][0]]))
            for v in np.vstack([np.zeros(3), np.eye(3)]):
                lin, ang = (np.array(a) for a in p.calculateJacobian(
                    world.robot, link, (inertial.T @ v).tolist(), values, zeros, zeros, physicsClientId=world.cid))
                point = origin + rotation @ v
                for column, joint in enumerate(dofs):
                    slot = tree.link[joint][0]
                    want_lin, want_ang = np.zeros(3), np.zeros(3)
                    if slot in above:
                        s = slots[slot]
                        axis, at = np.array([s[2], s[5], s[8]]), np.array(s[9:])
                        want_lin, want_ang = ((np.cross(axis, point - at), axis) if tree.slots[slot].revolute
                                              else (axis, np.zeros(3)))
                    worst = max(worst, np.abs(want_lin - lin[:, column]).max(), np.abs(want_ang - ang[:, column]).max())
    assert worst < 1e-9, f"{worst:.2e}"


def test_the_frames_are_getlinkstates_within_its_rounding(world):
    n = p.getNumJoints(world.robot, physicsClientId=world.cid)
    frames = LinkFrames(world, range(n))
    for q, _, grip in _configurations(world, 25, 5):
        slots = frames.slots(q.tolist(), grip)
        states = p.getLinkStates(world.robot, list(range(n)), computeForwardKinematics=True, physicsClientId=world.cid)
        for link, state in enumerate(states):
            f = frames.link_frame(slots, link)
            assert np.abs(np.array(f[9:]) - state[4]).max() < REPORT_ROUNDING
            assert np.abs(np.array(f[:9]).reshape(3, 3) - quat_to_matrix(state[5])).max() < REPORT_ROUNDING
            # The quaternion by Bullet's own branches: the sign PyBullet reports, not its negative.
            assert np.abs(np.array(quaternion(f)) - state[5]).max() < REPORT_ROUNDING


def test_the_ik_and_the_tcp_use_them_and_leave_the_world_alone(world):
    kin = ArmKinematics(world)
    assert kin.frames is not None
    home = kin.home
    world.set_arm(home)
    before = p.getLinkStates(world.robot, world.arm_indices, physicsClientId=world.cid)
    q = np.clip(home + 0.3, kin.lower, kin.upper)
    _, tcp, quat = kin.stacked_jacobian(q, 0.5)
    assert p.getLinkStates(world.robot, world.arm_indices, physicsClientId=world.cid) == before  # not set
    position, orientation = kin.tcp_pose(q)  # this one sets the world, as its callers expect
    assert np.array_equal(position, tcp) and np.array_equal(orientation, quat)
    state = p.getLinkState(world.robot, kin.tcp_index, computeForwardKinematics=True, physicsClientId=world.cid)
    reported = np.array(state[4]) + quat_to_matrix(state[5]) @ kin.offset
    assert np.abs(reported - position).max() < REPORT_ROUNDING
    assert np.array_equal(kin.tcp_position(), position)
    wrist = world.arm_indices[-1]
    world.set_arm(home)
    tcp_there, wrist_there = kin.tcp_and_origin(q, wrist)  # (the task's physics' hand axis)
    assert p.getLinkStates(world.robot, world.arm_indices, physicsClientId=world.cid) == before
    assert np.array_equal(tcp_there, position)
    world.set_arm(q)
    state = p.getLinkState(world.robot, wrist, computeForwardKinematics=True, physicsClientId=world.cid)
    assert np.abs(wrist_there - state[4]).max() < REPORT_ROUNDING


def test_a_world_without_its_urdf_reads_pybullets_frames():
    """A stand-in world (the Jacobian tests' rail arm) has no URDF path: kinematics asks PyBullet."""
    from types import SimpleNamespace

    loaded = load_profile(PROFILES[0], deep=False)
    with TwinWorld(loaded.profile, loaded.urdf_path) as real:
        stand_in = SimpleNamespace(**{k: getattr(real, k) for k in (
            "cid", "robot", "joint_index", "link_index", "movable", "arm_indices", "profile", "set_arm", "link_pose")})
        kin, fast = ArmKinematics(stand_in), ArmKinematics(real)
        assert kin.frames is None and fast.frames is not None
        q = fast.home + 0.1
        lin, ang, tcp, _ = kin.jacobian(q)
        lin2, ang2, tcp2, _ = fast.jacobian(q)
        assert np.abs(lin - lin2).max() < 1e-6 and np.abs(ang - ang2).max() < 1e-6 and np.abs(tcp - tcp2).max() < 1e-6
