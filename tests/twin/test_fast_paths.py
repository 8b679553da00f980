"""The headless run's faster paths (issue 17: simulated participants at 5× real time) give exactly
what they replaced: LAPACK called directly instead of through numpy.linalg, one joint reset for
arm and gripper instead of two, the IK's step cap on floats. Each is checked bit for bit against
the formulation it replaced (written out here as the reference), hostile values included."""

from __future__ import annotations

import math

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.motion.fastmath import clip
from telesim_gui.core.motion.ik_tracker import MAX_STEP, ROTATION_WEIGHT, IkTracker
from telesim_gui.core.twin import small_linalg
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import _rotation_error
from telesim_gui.core.twin.world import TwinWorld

ROBOTS = ["ur3_t42", "baxter"]


def _same(a, b) -> bool:
    return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


def test_eigh_and_solve_are_numpys_bit_for_bit():
    rng = np.random.default_rng(1)
    for k in range(3000):
        rows, cols = (6, 6 + k % 2) if k % 3 else (3, 6)
        J = rng.normal(size=(rows, cols)) * rng.uniform(1e-3, 2.0)
        if k % 4 == 0:
            J[:, 0] = J[:, 1] * (1 + 1e-9)  # near a singularity, where the IK damps
        A = J @ J.T  # as the IK makes it (numpy's symmetric product)
        w, V = small_linalg.eigh(A)
        w_ref, V_ref = np.linalg.eigh(A)
        assert _same(w, w_ref) and _same(V, V_ref), k
        assert V.flags.c_contiguous == V_ref.flags.c_contiguous  # products with V sum alike
        e = rng.normal(size=rows)
        x = rng.normal(size=rows)
        assert _same(V @ ((V.T @ e) / (w + 0.01)), V_ref @ ((V_ref.T @ e) / (w_ref + 0.01))), k
        damped = A + 0.05**2 * np.eye(rows)
        assert _same(small_linalg.solve(damped, x), np.linalg.solve(damped, x)), k


def test_eigh_and_solve_fail_as_numpy_does():
    nan = np.eye(6)
    nan[2, 3] = nan[3, 2] = np.nan
    assert _same(small_linalg.eigh(nan)[0], np.linalg.eigh(nan)[0])  # NaNs, no exception
    singular = np.zeros((3, 3))
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(singular, np.ones(3))
    with pytest.raises(np.linalg.LinAlgError):
        small_linalg.solve(singular, np.ones(3))


@pytest.fixture(scope="module", params=ROBOTS)
def world(request):
    loaded = load_profile(request.param, deep=False)
    w = TwinWorld(loaded.profile, loaded.urdf_path, implicit_cylinders=True)
    yield w
    w.close()


def test_one_reset_of_arm_and_gripper_leaves_the_frames_two_resets_and_fk_give(world):
    other = TwinWorld(world.profile, world.urdf_path, implicit_cylinders=True)
    try:
        g = world.profile.gripper
        links = list(range(p.getNumJoints(world.robot, physicsClientId=world.cid)))
        lo = np.array([j.lower for j in world.profile.arm.joints])
        hi = np.array([j.upper for j in world.profile.arm.joints])
        rng = np.random.default_rng(4)
        for k in range(300):
            q = rng.uniform(lo, hi)
            command = g.command_min if k % 3 == 0 else float(rng.uniform(g.command_min - 5, g.command_max + 5))
            world.set_arm(q)
            world.set_gripper(command)
            want = p.getLinkStates(world.robot, links, computeForwardKinematics=True, physicsClientId=world.cid)
            other.set_arm_and_gripper(q, command)
            got = p.getLinkStates(other.robot, links, physicsClientId=other.cid)
            assert got == want, k
        with pytest.raises(ValueError, match="joint values"):
            other.set_arm_and_gripper(q[:-1], g.command_min)
    finally:
        other.close()


class ReferenceIk(IkTracker):
    """IkTracker.track as it was written before: numpy's eigh, the step cap on arrays."""

    def track(self, q_seed, position, orientation):
        q = np.array(q_seed, dtype=float)
        for _ in range(self.iterations):
            J, pos, quat = self.kin.stacked_jacobian(q, ROTATION_WEIGHT)
            ex, ey, ez = (position - pos).tolist()
            rx, ry, rz = _rotation_error(quat, orientation)
            e = np.array((ex, ey, ez, rx * ROTATION_WEIGHT, ry * ROTATION_WEIGHT, rz * ROTATION_WEIGHT))
            ev, V = np.linalg.eigh(J @ J.T)
            top, bottom = float(ev[-1]), float(ev[0])
            condition = math.sqrt(max(top, 0.0) / max(bottom, 1e-24))
            ramp = min(max((condition - self.c_slow) / (self.c_stop - self.c_slow), 0.0), 1.0)
            lam2 = self.damping**2 + (ramp * self.singular_damping) ** 2
            pull = self.k_null * (self.kin.home - q)
            dq = J.T @ (V @ ((V.T @ (e - J @ pull)) / (ev + lam2))) + pull
            if self.joint_step_cap is not None:
                worst = float((np.abs(dq) / self.joint_step_cap).max())
                if worst > 1.0:
                    dq /= worst
            norm = math.sqrt(float(dq.dot(dq)))
            if norm > MAX_STEP:
                dq *= MAX_STEP / norm
            q = clip(q + dq, self.kin.lower, self.kin.upper)
        return q


def test_the_ik_step_is_the_reference_step_bit_for_bit(world):
    kin = ArmKinematics(world)
    n = len(kin.home)
    caps = np.linspace(0.002, 0.01, n)
    fast, ref = IkTracker(kin, iterations=2, joint_step_cap=caps), ReferenceIk(kin, iterations=2, joint_step_cap=caps)
    rng = np.random.default_rng(9)
    for k in range(400):
        if k == 200:  # the limits edited live: the cap is set again on both
            fast.joint_step_cap = ref.joint_step_cap = caps * 3
        if k == 300:
            fast.joint_step_cap = ref.joint_step_cap = None
        seed = rng.uniform(kin.lower, kin.upper)
        target_p, target_q = kin.tcp_pose(rng.uniform(kin.lower, kin.upper))
        if k % 50 == 7:  # hostile: a NaN joint makes both fail alike (the pipeline never seeds one)
            seed[k % n] = np.nan
            for ik in (fast, ref):
                with pytest.raises(np.linalg.LinAlgError):
                    ik.track(seed, target_p, target_q)
            continue
        if k % 50 == 9:  # a NaN target: the step is NaN, and so is the worst ratio of it to the cap
            target_p = target_p.copy()
            target_p[k % 3] = np.nan
            one = IkTracker(kin, joint_step_cap=fast.joint_step_cap)  # (a second step would start from NaN)
            one_ref = ReferenceIk(kin, joint_step_cap=ref.joint_step_cap)
            got, want = one.track(seed, target_p, target_q), one_ref.track(seed, target_p, target_q)
            assert np.isnan(got).all() and _same(got, want), k
            continue
        got, want = fast.track(seed, target_p, target_q), ref.track(seed, target_p, target_q)
        assert _same(got, want), k
