"""Opaque shapes of one link in one colour, drawn as one vertex array.

The overlays are made of many small boxes (a line is a thin box; a safety plane's border, the
workspace's edges and the axes are dozens of them, ~180 in all with the UR3's defaults), each
its own shape on its body's base. One draw call per box cost the renderer's thread ~5 ms of a
15 ms frame in Python and in moderngl's per-call work, on the 2 cores the pipeline and the
window share. Shapes that move together (one link) and look alike (one colour, opaque) are
merged, once, into a single mesh in the link's frame, and drawn with one call.

Translucent shapes stay one draw each: they are sorted back to front one by one, and a merged
sheet could not be. A group's colours are read from PyBullet every frame as before, so a plane
that turns grey gets a group of its own (built once, kept among the last MAX_BATCHES).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence

import numpy as np

from telesim_gui.render.gl.meshes import TriangleMesh

MAX_BATCHES = 64  # merged vertex arrays kept; colour flips of a few planes stay well within


def merged_mesh(parts: Sequence[tuple[TriangleMesh, np.ndarray]]) -> TriangleMesh:
    """One mesh of every (mesh, 4x4 local frame) part, in the frame the parts are given in.
    The frames are rigid (URDF origins), so winding and unit normals survive the move."""
    vertices, normals, faces, offset = [], [], [], 0
    for mesh, local in parts:
        rotation, shift = local[:3, :3], local[:3, 3]
        vertices.append(mesh.vertices.astype(np.float64) @ rotation.T + shift)
        normals.append(mesh.normals.astype(np.float64) @ rotation.T)
        faces.append(mesh.faces.astype(np.uint32) + offset)
        offset += len(mesh.vertices)
    return TriangleMesh(np.vstack(vertices).astype(np.float32), np.vstack(normals).astype(np.float32),
                        np.vstack(faces))


class ShapeBatches:
    """Merged vertex arrays by (body, link, colour, shape indices), built on first use.

    `upload(mesh)` makes a vertex array of a mesh (the scene's); `release(vao)` frees one."""

    def __init__(self, upload: Callable[[TriangleMesh], object], release: Callable[[object], None]):
        self._upload, self._release = upload, release
        self._arrays: OrderedDict[tuple, object] = OrderedDict()

    def __len__(self) -> int:
        return len(self._arrays)

    def array(self, body: int, link: int, rgba: tuple, parts: Sequence[tuple[int, TriangleMesh, np.ndarray]]):
        """The vertex array of `parts` ((shape index, mesh, local frame)), merged."""
        key = (body, link, tuple(rgba), tuple(index for index, _, _ in parts))
        vao = self._arrays.get(key)
        if vao is None:
            vao = self._upload(merged_mesh([(mesh, local) for _, mesh, local in parts]))
            self._arrays[key] = vao
            while len(self._arrays) > MAX_BATCHES:
                self._release(self._arrays.popitem(last=False)[1])
        else:
            self._arrays.move_to_end(key)
        return vao

    def forget(self, body: int) -> None:
        """The body was rebuilt or removed: its merged arrays describe shapes that are gone."""
        for key in [k for k in self._arrays if k[0] == body]:
            self._release(self._arrays.pop(key))

    def clear(self) -> None:
        for vao in self._arrays.values():
            self._release(vao)
        self._arrays.clear()
