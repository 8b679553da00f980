"""PyBullet poses (position, xyzw quaternion) as 4x4 matrices, many at once."""

from __future__ import annotations

import numpy as np


def pose_matrices(positions: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """(n, 4, 4) rigid transforms from (n, 3) positions and (n, 4) quaternions (x, y, z, w)."""
    x, y, z, w = np.asarray(quaternions, np.float64).T
    n = len(x)
    out = np.zeros((n, 4, 4))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    out[:, :3, 3] = positions
    out[:, 3, 3] = 1.0
    return out
