"""Triangle meshes for PyBullet's primitive shapes: the table, cubes, target, decor, overlays.

The sizes follow getVisualShapeData's `dimensions`: a box gives its full extents, a sphere
its radius first, a cylinder or capsule its length then its radius.
"""

from __future__ import annotations

import trimesh

from telesim_gui.core.twin.bullet import p

SPHERE_SUBDIVISIONS = 2  # 320 triangles: round at any size the twin view shows a marker
ROUND_SECTIONS = 24  # around a cylinder or capsule


def tessellate(geom: int, dims) -> trimesh.Trimesh | None:
    """The shape as triangles in its own frame, or None for a kind this renderer does not draw."""
    dims = [float(d) for d in dims]
    if geom == p.GEOM_BOX:
        return trimesh.creation.box(extents=dims[:3])
    if geom == p.GEOM_SPHERE:
        return trimesh.creation.icosphere(SPHERE_SUBDIVISIONS, radius=dims[0])
    if geom == p.GEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=dims[1], height=dims[0], sections=ROUND_SECTIONS)
    if geom == p.GEOM_CAPSULE:
        return trimesh.creation.capsule(height=dims[0], radius=dims[1], count=[ROUND_SECTIONS, ROUND_SECTIONS])
    return None
