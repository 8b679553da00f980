"""IK as a tracking stage: a couple of damped-least-squares steps per cycle from the last command.

Each cycle continues converging from where the arm is commanded, so a moving target is followed
without a full solve. The damping grows as the arm nears a singularity (manipulability falls),
which keeps joint steps finite there; the null space pulls towards home, so a redundant arm does
not drift into odd postures; an unreachable target is approached as closely as the arm allows.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import rotation_error

ROTATION_WEIGHT = 0.5  # m per rad in the task error
MAX_STEP = 0.2  # rad per iteration


class IkTracker:
    def __init__(self, kin: ArmKinematics, iterations: int = 1, damping: float = 0.01,
                 singular_damping: float = 0.08, manipulability_threshold: float = 0.002,
                 nullspace_gain: float = 0.02):
        self.kin = kin
        self.iterations = iterations
        self.damping = damping
        self.singular_damping = singular_damping
        self.w0 = manipulability_threshold
        self.k_null = nullspace_gain
        self.position_error = 0.0
        self.angle_error = 0.0

    def track(self, q_seed, position, orientation) -> np.ndarray:
        q = np.array(q_seed, dtype=float)
        n = len(q)
        for _ in range(self.iterations):
            jl, ja, pos, quat = self.kin.jacobian(q)
            e_pos = position - pos
            e_rot = rotation_error(quat, orientation)
            self.position_error = float(np.linalg.norm(e_pos))
            self.angle_error = float(np.linalg.norm(e_rot))
            J = np.vstack([jl, ja * ROTATION_WEIGHT])
            e = np.concatenate([e_pos, e_rot * ROTATION_WEIGHT])
            JJt = J @ J.T
            w = np.sqrt(max(np.linalg.det(JJt), 0.0))
            lam2 = self.damping**2
            if w < self.w0:
                lam2 += (1.0 - w / self.w0) ** 2 * self.singular_damping**2
            inv = np.linalg.inv(JJt + lam2 * np.eye(J.shape[0]))
            J_pinv = J.T @ inv
            dq = J_pinv @ e + (np.eye(n) - J_pinv @ J) @ (self.k_null * (self.kin.home - q))
            norm = np.linalg.norm(dq)
            if norm > MAX_STEP:
                dq *= MAX_STEP / norm
            q = np.clip(q + dq, self.kin.lower, self.kin.upper)
        return q
