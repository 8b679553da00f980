"""IK as a tracking stage: a couple of damped-least-squares steps per cycle from the last command.

Each cycle continues converging from where the arm is commanded, so a moving target is followed
without a full solve. The damping grows as the arm nears a singularity (manipulability falls),
which keeps joint steps finite there; the null space pulls towards home, so a redundant arm does
not drift into odd postures; an unreachable target is approached as closely as the arm allows.
"""

from __future__ import annotations

import math

import numpy as np

from telesim_gui.core.motion.fastmath import clip
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.small_linalg import eigh
from telesim_gui.core.twin.transforms import _rotation_error

ROTATION_WEIGHT = 0.5  # m per rad in the task error
MAX_STEP = 0.2  # rad per iteration


class IkTracker:
    def __init__(self, kin: ArmKinematics, iterations: int = 1, damping: float = 0.01,
                 singular_damping: float = 0.1, condition_slow: float = 17.0, condition_stop: float = 30.0,
                 nullspace_gain: float = 0.02, joint_step_cap=None):
        """`condition_slow`/`condition_stop`: where damping starts to grow and where it is full
        (MoveIt Servo's singularity thresholds). `joint_step_cap`: the most each joint's solution
        may move per cycle — a little over what the caps let the arm follow, so that a
        near-singular pose cannot make the target itself spike."""
        self.kin = kin
        self.iterations = iterations
        self.damping = damping
        self.singular_damping = singular_damping
        self.c_slow, self.c_stop = condition_slow, condition_stop
        self.k_null = nullspace_gain
        self.joint_step_cap = joint_step_cap
        self.position_error = 0.0
        self.angle_error = 0.0
        self.condition = 1.0

    @property
    def joint_step_cap(self) -> np.ndarray | None:
        return self._cap_array

    @joint_step_cap.setter
    def joint_step_cap(self, cap) -> None:
        # (Set again when the limits change live.) Kept as floats too, for the per-cycle check.
        self._cap_array = None if cap is None else np.asarray(cap, float)
        self._caps = None if cap is None else self._cap_array.tolist()

    def track(self, q_seed, position, orientation) -> np.ndarray:
        # Scalars stay Python floats and small vectors are built once: numpy's per-call cost
        # (~1 µs) is most of this function's time at 500 Hz. The operations are the same ones.
        q = np.array(q_seed, dtype=float)
        px, py, pz = np.asarray(position, dtype=float).tolist()
        for _ in range(self.iterations):
            J, (tx, ty, tz), quat = self.kin.stacked_jacobian_floats(q, ROTATION_WEIGHT)
            ex, ey, ez = px - tx, py - ty, pz - tz  # (position − pos, element by element)
            rx, ry, rz = _rotation_error(quat, orientation)
            self.position_error = math.sqrt(ex * ex + ey * ey + ez * ez)
            self.angle_error = math.sqrt(rx * rx + ry * ry + rz * rz)
            e = np.array((ex, ey, ez, rx * ROTATION_WEIGHT, ry * ROTATION_WEIGHT, rz * ROTATION_WEIGHT))
            # The singular values of J are the square roots of J·Jᵀ's eigenvalues, and J·Jᵀ (6×6)
            # is needed anyway: half the cost of an SVD of J. Its eigenvectors V also give the
            # damped inverse, (J·Jᵀ + λ²)⁻¹ = V·diag(1/(σ² + λ²))·Vᵀ, without a second solve.
            ev, V = eigh(J @ J.T)
            top, bottom = float(ev[-1]), float(ev[0])
            self.condition = math.sqrt(max(top, 0.0) / max(bottom, 1e-24))
            ramp = min(max((self.condition - self.c_slow) / (self.c_stop - self.c_slow), 0.0), 1.0)
            lam2 = self.damping**2 + (ramp * self.singular_damping) ** 2
            pull = self.k_null * (self.kin.home - q)
            # J⁺·e + (I − J⁺J)·pull = J⁺·(e − J·pull) + pull, without the n×n matrix
            dq = J.T @ (V @ ((V.T @ (e - J @ pull)) / (ev + lam2))) + pull
            if self._caps is not None:
                worst = _worst_ratio(dq.tolist(), self._caps)
                if worst > 1.0:
                    dq /= worst  # shrink the whole step: the direction (and the task) is kept
            norm = math.sqrt(float(dq.dot(dq)))  # np.linalg.norm's own sum, without its checks
            if norm > MAX_STEP:
                dq *= MAX_STEP / norm
            q = clip(q + dq, self.kin.lower, self.kin.upper)
        return q


def _worst_ratio(dq: list[float], caps: list[float]) -> float:
    """max(|dq| / caps) on floats, as numpy's max gives it: a NaN anywhere makes it NaN."""
    worst = 0.0
    for i, (d, cap) in enumerate(zip(dq, caps, strict=True)):
        r = abs(d) / cap
        if i == 0 or r > worst or r != r:
            worst = r
        if worst != worst:
            break
    return worst
