"""The fast paths the headless autopilot runs on give exactly what the array code gave.

For speed (issue 17: simulated participants in minutes), the 500 Hz loop works on Python floats
where numpy's per-call cost dominated (6- and 7-joint vectors, quaternions), and reads link
frames as PyBullet's joint reset left them instead of recomputing them. Each is checked here
bit for bit against the formulation it replaced (kept below as the reference), hostile values
included, so the safety filter's behaviour is the same, not merely close.
"""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.motion.joint_limiter import (
    FEEDBACK_SHARE,
    FEEDFORWARD_HOLD_S,
    FEEDFORWARD_TAU_S,
    JointLimiter,
)
from telesim_gui.core.task.physics import TaskPhysics, tcp_pose_of
from telesim_gui.core.twin import transforms
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import ArmKinematics
from tests.support.twin_world import profile_world

ROBOTS = ["ur3_t42", "baxter"]


def _braking(distance, accel, dt):
    distance = np.maximum(distance, 0.0)
    return np.maximum(accel * dt * (np.sqrt(0.25 + 2.0 * distance / (accel * dt * dt)) - 0.75), 0.0)


class ArrayLimiter(JointLimiter):
    """JointLimiter.step and stop_point as they were written on arrays: the reference."""

    def step(self, q, v, q_target, scale: float = 1.0):
        dt, a = self.dt, self.amax
        vmax = self.vmax * self.speed_scale
        q_target = np.asarray(q_target, dtype=float)
        self.cycles_since_change += 1
        if self.prev_target is None:
            self.v_ff = np.zeros_like(q_target)
        elif np.any(q_target != self.prev_target):
            measured = (q_target - self.prev_target) / (self.cycles_since_change * dt)
            alpha = 1.0 - np.exp(-self.cycles_since_change * dt / FEEDFORWARD_TAU_S)
            self.v_ff = self.v_ff + alpha * (measured - self.v_ff)
            self.cycles_since_change = 0
        elif self.cycles_since_change * dt > FEEDFORWARD_HOLD_S:
            self.v_ff = np.zeros_like(q_target)
        self.prev_target = q_target.copy()
        v_ff = np.clip(self.v_ff, -vmax, vmax)
        err = q_target - q
        v_fb = np.sign(err) * np.minimum(np.abs(err) / dt, _braking(np.abs(err), FEEDBACK_SHARE * a, dt))
        v_des = np.clip((v_ff + v_fb) * scale, -vmax, vmax)
        up, down = _braking(self.upper - q, a, dt), _braking(q - self.lower, a, dt)
        v_des = np.maximum(np.minimum(v_des, up), -down)
        # One share of every joint's change of speed, the largest the caps allow (a NaN joint sets none).
        change = np.abs(v_des - v)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = float(np.min(np.where(change > a * dt, a * dt / change, 1.0)))
        if share < 1.0:
            v_des = np.maximum(np.minimum(v + share * (v_des - v), up), -down)
        v_new = np.clip(v_des, v - a * dt, v + a * dt)
        q_new = np.clip(q + v_new * dt, self.lower, self.upper)
        return q_new, (q_new - q) / dt

    def stop_point(self, q, v):
        speed = np.abs(v)
        if not (speed > 1e-12).any():
            return q.copy()
        t_stop = float(np.max(speed / (2 * self.amax))) + self.dt / 2
        return q + v * t_stop


def _same(a, b) -> bool:
    return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_limiter_on_floats_is_the_array_limiter_bit_for_bit(robot):
    profile = load_profile(robot, deep=False).profile
    fast, ref = JointLimiter(profile, 0.002), ArrayLimiter(profile, 0.002)
    rng = np.random.default_rng(7)
    n = len(profile.arm.joints)
    q, v = np.array(profile.arm.home, float), np.zeros(n)
    hostile = [np.full(n, np.nan), np.full(n, np.inf), np.full(n, -np.inf), fast.upper + 3, fast.lower - 3,
               np.where(np.arange(n) % 2, np.nan, 0.1)]
    target = q
    for k in range(3000):
        if k % 40 == 0:
            target = rng.uniform(fast.lower - 0.5, fast.upper + 0.5)
        moving = target + 0.02 * np.sin(k * 0.05 + np.arange(n))
        aim = hostile[k % len(hostile)] if k % 97 == 0 else (moving if k % 3 else target)
        if k % 501 == 0 or k % 97 == 1:  # (after a hostile target: start afresh, as a re-engage does)
            fast.forget_target()
            ref.forget_target()
        scale = 1.0 if k % 5 else float(rng.uniform(0.1, 1.0))
        got, want = fast.step(q, v, aim, scale), ref.step(q, v, aim, scale)
        assert _same(got[0], want[0]) and _same(got[1], want[1]), k
        assert _same(fast.stop_point(*got), ref.stop_point(*want)), k
        assert _same(fast.v_ff, ref.v_ff)
        if np.all(np.isfinite(got[0])):  # a NaN state is not carried on (the pipeline never has one)
            q, v = got


def test_the_quaternion_helpers_on_floats_are_the_array_ones():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        a, b = rng.normal(size=4), rng.normal(size=4)
        a /= np.linalg.norm(a)
        b /= np.linalg.norm(b)
        product = np.array([a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
                            a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
                            a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
                            a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]])
        assert np.array_equal(transforms.quat_multiply(a, b), product)
        dq = transforms.quat_multiply(b, np.array([-a[0], -a[1], -a[2], a[3]]))
        dq = -dq if dq[3] < 0 else dq
        s = np.linalg.norm(dq[:3])
        error = dq[:3] / s * 2.0 * np.arctan2(s, dq[3])
        assert np.array_equal(transforms.rotation_error(a, b), error)
        assert transforms.angle_between(a, b) == float(np.linalg.norm(error))
    assert np.array_equal(transforms.rotation_error(a, a), np.zeros(3))


@pytest.fixture(scope="module", params=ROBOTS)
def world(request):
    yield from profile_world(request.param)


def test_a_joint_reset_leaves_every_link_frame_as_forward_kinematics_gives_it(world):
    """What ArmKinematics and the task's physics rely on to skip computeForwardKinematics: right
    after set_arm (and set_gripper), the frames PyBullet reports equal recomputed ones."""
    rng = np.random.default_rng(5)
    arm = world.profile.arm
    links = list(range(p.getNumJoints(world.robot, physicsClientId=world.cid)))
    g = world.profile.gripper
    for k in range(60):
        world.set_arm(rng.uniform([j.lower for j in arm.joints], [j.upper for j in arm.joints]))
        if k % 2:
            world.set_gripper(float(rng.uniform(g.command_min, g.command_max)))
        as_left = p.getLinkStates(world.robot, links, physicsClientId=world.cid)
        recomputed = p.getLinkStates(world.robot, links, computeForwardKinematics=True, physicsClientId=world.cid)
        assert [s[:6] for s in as_left] == [s[:6] for s in recomputed]


def test_the_stacked_jacobian_is_the_two_halves_stacked(world):
    """The IK's J in one array: the same values and the same (column-major) layout as
    np.vstack([linear, angular × w]) made, so BLAS gives J·Jᵀ bit for bit as before."""
    kin = ArmKinematics(world)
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(kin.lower, kin.upper)
        lin, ang, tcp, quat = kin.jacobian(q)
        J, tcp2, quat2 = kin.stacked_jacobian(q, 0.5)
        ref = np.vstack([lin, ang * 0.5])
        assert np.array_equal(J, ref) and J.strides == ref.strides
        assert np.array_equal(J @ J.T, ref @ ref.T)
        assert np.array_equal(tcp, tcp2) and np.array_equal(quat, quat2)
        pos, orn = kin.tcp_pose(q)
        assert np.array_equal(pos, kin.tcp_position()) and np.array_equal(pos, tcp) and np.array_equal(orn, quat)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_idle_check_reads_the_hand_as_pybullet_places_it(robot):
    """The task physics' idle check and its TCP come from the float kinematics (no joint reset):
    the hand's axis and the TCP they give are PyBullet's at the same arm values."""
    physics = TaskPhysics(load_profile(robot, deep=False))
    try:
        rng = np.random.default_rng(11)
        arm = physics.profile.arm
        for _ in range(20):
            q = rng.uniform([j.lower for j in arm.joints], [j.upper for j in arm.joints])
            ends = physics.fk.tcp_and_origin(q, physics._wrist)
            assert ends is not None  # the float path is the one taken on the study robots
            physics._q = q
            pose = tcp_pose_of(physics)
            physics.kin.set_arm(q)
            tcp, origin = physics._segment()
            assert np.allclose(ends[0], tcp, atol=1e-9) and np.allclose(ends[1], origin, atol=1e-9)
            ref_p, ref_q = physics.fk.tcp_pose(q)
            assert np.allclose(pose[0], ref_p, atol=1e-9)
            assert min(np.abs(pose[1] - ref_q).max(), np.abs(pose[1] + ref_q).max()) < 1e-9
    finally:
        physics.close()
