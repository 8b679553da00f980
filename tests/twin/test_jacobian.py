"""The IK's Jacobian, worked out from the joints' frames, equals PyBullet's and the finite
differences of the TCP pose, on both robots (Baxter's inertial frames are turned against its
link frames, which a Jacobian built from the wrong frame gets wrong by up to 0.5)."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import rotation_error
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def kin(request):
    loaded = load_profile(request.param, deep=False)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    yield ArmKinematics(world)
    world.close()


def _configurations(kin, n=25):
    rng = np.random.default_rng(11)
    return [kin.home, *(rng.uniform(kin.lower, kin.upper) for _ in range(n))]


def test_it_equals_pybullets_jacobian(kin):
    for q in _configurations(kin):
        lin, ang, tcp, quat = kin.jacobian(q)
        ref_lin, ref_ang = kin.jacobian_from_bullet(q)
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
