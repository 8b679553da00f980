"""A safety plane as the collision check sees it: the top face of a slab on its forbidden side.

A distance query needs a body; a half-space is not one. The slab is metres wide and deep, so a
link can only reach the forbidden side through its top face, which lies on the plane.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.bullet import p

PLANE_THICKNESS = 10.0  # m: a safety plane is the face of a slab this deep


def plane_slab(cid: int, point, normal) -> int:
    """A half-space as a thick box whose top face lies on the plane, on its forbidden side."""
    n = np.asarray(normal, dtype=float)
    center = np.asarray(point, dtype=float) - n * PLANE_THICKNESS / 2
    # Any rotation taking +z onto the normal will do: the slab is square across.
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = np.linalg.norm(axis), float(np.dot(z, n))
    if s < 1e-9:
        quat = [0, 0, 0, 1] if c > 0 else [1, 0, 0, 0]
    else:
        angle = np.arctan2(s, c)
        quat = [*(axis / s * np.sin(angle / 2)), np.cos(angle / 2)]
    half = [50.0, 50.0, PLANE_THICKNESS / 2]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    return p.createMultiBody(0, shape, -1, center.tolist(), quat, physicsClientId=cid)
