"""Vertex normals that are smooth across gentle curves and split at creases.

Smooth normals everywhere make a box look like a pillow; one normal per face makes a decimated
cylinder look cut from facets. Each corner of a face averages the normals of the faces around
its vertex that lie within the crease angle of its own face, as modelling tools do. Plain
numpy: trimesh's own version needs a graph library (scipy or networkx) for nothing else.
"""

from __future__ import annotations

import math

import numpy as np

CREASE_ANGLE = math.radians(30)


def crease_normals(vertices: np.ndarray, faces: np.ndarray, crease: float = CREASE_ANGLE):
    """(vertices, normals, faces), vertices repeated where a crease splits their normal.

    `vertices` must be shared between the faces that meet at them (merge them first).
    """
    vertices = np.asarray(vertices, np.float64)
    faces = np.asarray(faces, np.int64)
    tri = vertices[faces]
    weighted = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length: twice the area
    unit = weighted / np.maximum(np.linalg.norm(weighted, axis=1, keepdims=True), 1e-30)

    corner_vertex = faces.ravel()
    corner_face = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(corner_vertex, kind="stable")
    sorted_vertex = corner_vertex[order]
    starts = np.searchsorted(sorted_vertex, sorted_vertex, side="left")
    sizes = np.searchsorted(sorted_vertex, sorted_vertex, side="right") - starts
    # Every pair of corners around the same vertex: corner i sees the faces of corners j.
    i = np.repeat(np.arange(len(order)), sizes)
    j = starts[i] + (np.arange(len(i)) - np.repeat(np.cumsum(sizes) - sizes, sizes))
    face_i, face_j = corner_face[order[i]], corner_face[order[j]]
    keep = np.einsum("ij,ij->i", unit[face_i], unit[face_j]) >= math.cos(crease)
    normals = np.zeros((len(order), 3))
    for axis in range(3):
        normals[:, axis] = np.bincount(i[keep], weights=weighted[face_j[keep], axis], minlength=len(order))
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    corner_normals = np.empty_like(normals)
    corner_normals[order] = normals

    # Corners of one vertex that ended up with the same normal share a vertex again.
    quantised = np.round(corner_normals * 1e4).astype(np.int64)
    keys = np.column_stack([corner_vertex, quantised])
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return (vertices[corner_vertex[first]].astype(np.float32), corner_normals[first].astype(np.float32),
            inverse.reshape(-1, 3).astype(np.uint32))
