"""The IK's Jacobian, worked out from the joints' frames, equals PyBullet's and the finite
differences of the TCP pose, on both robots (Baxter's inertial frames are turned against its
link frames, which a Jacobian built from the wrong frame gets wrong by up to 0.5)."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import quat_to_matrix, rotation_error
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def kin(request):
    loaded = load_profile(request.param, deep=False)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    yield ArmKinematics(world)
    world.close()


def bullet_jacobian(kin, q) -> tuple[np.ndarray, np.ndarray]:
    """(linear, angular) at the TCP from PyBullet's calculateJacobian, the reference."""
    kin.world.set_arm(q)
    robot, cid = kin.world.robot, kin.cid
    state = p.getLinkState(robot, kin.tcp_index, computeForwardKinematics=True, physicsClientId=cid)
    com_pos, com_q, link_pos, link_q = map(np.array, (state[0], state[1], state[4], state[5]))
    tcp = link_pos + quat_to_matrix(link_q) @ kin.offset
    local = quat_to_matrix(com_q).T @ (tcp - com_pos)  # it wants the point in the COM frame
    positions = [s[0] for s in p.getJointStates(robot, [kin.world.joint_index[n] for n in kin.dof_order],
                                                physicsClientId=cid)]
    zeros = [0.0] * len(positions)
    lin, ang = p.calculateJacobian(robot, kin.tcp_index, local.tolist(), positions, zeros, zeros, physicsClientId=cid)
    return np.array(lin)[:, kin.arm_columns], np.array(ang)[:, kin.arm_columns]


def _configurations(kin, n=25):
    rng = np.random.default_rng(11)
    return [kin.home, *(rng.uniform(kin.lower, kin.upper) for _ in range(n))]


def test_it_equals_pybullets_jacobian(kin):
    for q in _configurations(kin):
        lin, ang, tcp, quat = kin.jacobian(q)
        ref_lin, ref_ang = bullet_jacobian(kin, q)
        assert lin.shape == ref_lin.shape == (3, len(q))
        assert np.allclose(lin, ref_lin, atol=1e-6)
        assert np.allclose(ang, ref_ang, atol=1e-6)
        p, o = kin.tcp_pose(q)
        assert np.allclose(tcp, p, atol=1e-9) and np.allclose(quat, o, atol=1e-9)


def test_it_predicts_how_the_tcp_moves(kin):
    # Central differences over ±1 mrad: PyBullet keeps poses in single precision (~1e-7), so a
    # smaller step would measure its round-off, not the motion.
    eps = 1e-3
    for q in _configurations(kin, 8):
        lin, ang, _, _ = kin.jacobian(q)
        for i in range(len(q)):
            lo, hi = q.copy(), q.copy()
            lo[i] -= eps
            hi[i] += eps
            (p_lo, o_lo), (p_hi, o_hi) = kin.tcp_pose(lo), kin.tcp_pose(hi)
            assert np.allclose((p_hi - p_lo) / (2 * eps), lin[:, i], atol=2e-3)
            assert np.allclose(rotation_error(o_lo, o_hi) / (2 * eps), ang[:, i], atol=2e-3)


RAIL_ARM = """<?xml version="1.0"?>
<robot name="rail_arm">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="rail" type="prismatic"><parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <link name="carriage"><inertial><origin xyz="0.02 0 0.01" rpy="0.4 -0.2 0.7"/><mass value="1"/>
    <inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.05"/></geometry></collision></link>
  <joint name="turn" type="revolute"><parent link="carriage"/><child link="upper"/>
    <origin xyz="0 0 0.05" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="upper"><inertial><origin xyz="0 0 0.15" rpy="0 0.5 0"/><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision></link>
  <joint name="lift" type="revolute"><parent link="upper"/><child link="tool"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="tool"><inertial><origin xyz="0.1 0 0" rpy="-0.3 0 0.2"/><mass value="0.5"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.04 0.04"/></geometry></collision></link>
</robot>
"""


def test_a_prismatic_joint_moves_the_tcp_along_its_axis(tmp_path):
    """Neither built-in arm has a prismatic joint (a linear rail has): an arm with one, and
    inertial frames turned against every link frame."""
    from types import SimpleNamespace

    urdf = tmp_path / "rail_arm.urdf"
    urdf.write_text(RAIL_ARM)
    cid = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        joint_index, link_index = {}, {"base": -1}
        for i in range(p.getNumJoints(robot, physicsClientId=cid)):
            info = p.getJointInfo(robot, i, physicsClientId=cid)
            joint_index[info[1].decode()] = i
            link_index[info[12].decode()] = i
        names = ["rail", "turn", "lift"]
        arm_indices = [joint_index[n] for n in names]
        joints = [SimpleNamespace(name=n, lower=lo, upper=hi) for n, lo, hi in
                  zip(names, (-0.5, -3, -2), (0.5, 3, 2), strict=True)]
        arm = SimpleNamespace(joints=joints, joint_names=names, home=[0.1, 0.2, 0.3], tcp_link="tool",
                              tcp_offset=SimpleNamespace(xyz=(0.2, 0.0, 0.01), rpy=(0.0, 0.1, 0.0)))
        world = SimpleNamespace(
            cid=cid, robot=robot, joint_index=joint_index, link_index=link_index, movable=names,
            arm_indices=arm_indices, profile=SimpleNamespace(arm=arm, safety=SimpleNamespace(joint_margin=0.0)),
            set_arm=lambda q: p.resetJointStatesMultiDof(robot, arm_indices, [[float(v)] for v in q],
                                                         physicsClientId=cid),
            link_pose=lambda link: tuple(np.array(v) for v in p.getLinkState(
                robot, link_index[link], computeForwardKinematics=True, physicsClientId=cid)[4:6]))
        kin = ArmKinematics(world)
        assert kin._prismatic == [True, False, False]
        # Finite differences only: on this arm PyBullet's calculateJacobian is off by up to half
        # on the revolute columns (the differences say so), so it cannot be the reference here.
        test_it_predicts_how_the_tcp_moves(kin)
        lin, ang, _, _ = kin.jacobian(np.array([0.1, 0.2, 0.3]))
        assert np.allclose(ang[:, 0], 0.0)  # sliding turns nothing
        assert np.isclose(np.linalg.norm(lin[:, 0]), 1.0)  # and moves the TCP one for one
    finally:
        p.disconnect(cid)
