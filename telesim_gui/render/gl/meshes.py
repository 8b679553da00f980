"""A robot's visual meshes as triangles: read once, decimated to a budget, cached on disk.

Reading Baxter's COLLADA files takes seconds and decimating them seconds more, so the result is
kept as one npz per body under the user cache folder, keyed by the body's mesh files (path,
mtime, size) and the budget: a second start loads arrays, an edited mesh or budget rebuilds.
The budget is per body, so the whole robot stays drawable at frame rate on a CPU rasteriser
however finely its meshes were modelled (Baxter ships 410k triangles).
"""

from __future__ import annotations

import hashlib
import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from telesim_gui.core import paths
from telesim_gui.render.gl.normals import crease_normals

# Per body. On llvmpipe each 10k triangles cost about 2 ms a frame; below 40k Baxter's arms
# and torso turn visibly faceted, while the UR3 (69k as modelled) looks the same at 30k.
ROBOT_TRIANGLE_BUDGET = 40_000
SMALL_MESH = 200  # triangles: meshes this small are kept whole, decimation would only break them
CACHE_FORMAT = 1  # bump when what is stored changes


class MeshUnavailable(RuntimeError):
    """A mesh file could not be read; the message names the file and says why."""


@dataclass(frozen=True)
class TriangleMesh:
    """Triangles ready for a vertex buffer, in the shape's own frame (metres)."""

    vertices: np.ndarray  # (n, 3) float32
    normals: np.ndarray  # (n, 3) float32, unit length
    faces: np.ndarray  # (m, 3) uint32, counter-clockwise seen from outside

    @property
    def triangles(self) -> int:
        return len(self.faces)

    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh) -> TriangleMesh:
        mesh = mesh.copy()
        # DAE files repeat each vertex per face: shared again, normals can be smoothed across
        # faces, and split again only where crease_normals finds an edge.
        mesh.merge_vertices()
        return cls(*crease_normals(mesh.vertices, mesh.faces))

    def scaled(self, scale) -> TriangleMesh:
        scale = np.asarray(scale, np.float32)
        if np.allclose(scale, 1.0):
            return self
        normals = self.normals / np.where(scale == 0, 1.0, scale)
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        # A mirroring scale turns the winding inside out, and back-face culling would then
        # show the inside of the part.
        faces = self.faces[:, ::-1].copy() if np.prod(np.sign(scale)) < 0 else self.faces
        return TriangleMesh(self.vertices * scale, normals.astype(np.float32), faces)


@dataclass(frozen=True)
class BodyMeshes:
    meshes: dict[str, TriangleMesh]  # by the file name PyBullet reports
    source_triangles: int  # before decimation, counting a file once per shape that uses it
    from_cache: bool


# --- reading ------------------------------------------------------------------------------
def read_mesh_file(path: Path) -> trimesh.Trimesh:
    """The file's triangles as one mesh in the frame PyBullet gives it. MeshUnavailable if not."""
    if not path.is_file():
        raise MeshUnavailable(f"mesh file not found: {path}")
    try:
        # Read as PyBullet reads it, node transforms included (the tests compare silhouettes
        # with TinyRenderer's, Baxter's Y_UP torso and gripper among them).
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh and its format readers raise anything at all
        raise MeshUnavailable(f"cannot read mesh file {path}: {type(exc).__name__}: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshUnavailable(f"mesh file has no triangles: {path}")
    return mesh


def decimate(mesh: trimesh.Trimesh, keep: float) -> trimesh.Trimesh:
    """About `keep` of the triangles, by quadric edge collapse (shape kept, detail dropped)."""
    import fast_simplification

    mesh = mesh.copy()
    mesh.merge_vertices()  # edge collapse needs the faces to share their vertices
    vertices, faces = fast_simplification.simplify(
        mesh.vertices.astype(np.float32), mesh.faces.astype(np.int32), target_reduction=1.0 - keep)
    return trimesh.Trimesh(vertices, faces, process=False)


# --- a body's meshes, with the cache ---------------------------------------------------------
def mesh_stamps(files) -> list[tuple[str, int, int, int]]:
    """(real path, mtime, size, uses) of each file, sorted: what a cache entry built from them
    is keyed by, so an edited or replaced mesh file is read again."""
    uses = Counter(files)
    stamps = []
    for name in sorted(uses):
        real = Path(name).resolve()  # the ghost robot reaches the same files through symlinks
        stat = real.stat()
        stamps.append((str(real), stat.st_mtime_ns, stat.st_size, uses[name]))
    return stamps


def _cache_file(uses: Counter, budget: int) -> Path:
    key = hashlib.sha1(repr((CACHE_FORMAT, budget, mesh_stamps(uses.elements()))).encode()).hexdigest()[:20]
    return paths.user_cache_dir() / "gl-meshes" / f"{key}.npz"


# Stand-in file -> the mesh file it stands for (render/gl/draw_model.py's decimated OBJ copies,
# which PyBullet loads in their place); filled in the renderer's process as it builds its world.
_STAND_INS: dict[str, str] = {}


def register_stand_ins(stand_ins: dict[str, str]) -> None:
    _STAND_INS.update(stand_ins)


def _read_cache(path: Path, files: list[str]) -> tuple[dict[str, TriangleMesh], int] | None:
    """(meshes by file name, triangles before decimation), or None if there is no usable entry."""
    try:
        with np.load(path, allow_pickle=False) as data:
            stored = [str(s) for s in data["files"]]
            meshes = [TriangleMesh(data[f"v{i}"], data[f"n{i}"], data[f"f{i}"]) for i in range(len(stored))]
            source = int(data["source_triangles"])
    except (OSError, KeyError, ValueError):
        return None  # absent, or half written by a process that died: build it again
    by_real = {str(Path(name).resolve()): mesh for name, mesh in zip(stored, meshes, strict=True)}
    try:
        found = {name: by_real[str(Path(name).resolve())] for name in files}
    except KeyError:
        return None
    return found, source


def _write_cache(path: Path, meshes: dict[str, TriangleMesh], source: int) -> None:
    names = list(meshes)
    arrays = {"files": np.array([str(Path(n).resolve()) for n in names]),
              "source_triangles": np.array(source)}
    for i, name in enumerate(names):
        m = meshes[name]
        arrays.update({f"v{i}": m.vertices, f"n{i}": m.normals, f"f{i}": m.faces})
    partial = path.with_name(f"{path.stem}.{os.getpid()}.partial.npz")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(partial, **arrays)
        partial.replace(path)  # two renderers building at once each write whole files
    except OSError:
        pass  # a read-only or full cache folder costs the next start time, not this one its picture


def load_body_meshes(files: list[str], budget: int = ROBOT_TRIANGLE_BUDGET) -> BodyMeshes:
    """The mesh file of each of a body's shapes, the big ones decimated so the body fits the budget.

    A file listed twice is drawn twice (Baxter's two arms share theirs) and counts twice. The
    budget is shared in proportion to each mesh's triangles, after the small meshes, which are
    kept whole. MeshUnavailable names the first file that cannot be read.
    """
    sources = {name: _STAND_INS.get(name, name) for name in files}
    if any(source != name for name, source in sources.items()):
        # The triangles of the files they stand for, by the names asked: the same picture.
        real = load_body_meshes([sources[name] for name in files], budget)
        return BodyMeshes({name: real.meshes[source] for name, source in sources.items()},
                          real.source_triangles, real.from_cache)
    uses = Counter(files)
    missing = [name for name in uses if not Path(name).is_file()]
    if missing:
        raise MeshUnavailable(f"mesh file not found: {missing[0]}")
    cache = _cache_file(uses, budget)
    cached = _read_cache(cache, list(uses))
    if cached is not None:
        return BodyMeshes(*cached, from_cache=True)
    raw = {name: read_mesh_file(Path(name)) for name in uses}
    source = sum(len(m.faces) * uses[name] for name, m in raw.items())
    small = sum(len(m.faces) * uses[name] for name, m in raw.items() if len(m.faces) <= SMALL_MESH)
    keep = 1.0 if source <= budget else max(0.01, (budget - small) / max(1, source - small))
    meshes = {}
    for name, mesh in raw.items():
        if keep < 1.0 and len(mesh.faces) > SMALL_MESH:
            mesh = decimate(mesh, keep)
        meshes[name] = TriangleMesh.from_trimesh(mesh)
    _write_cache(cache, meshes, source)
    return BodyMeshes(meshes, source, from_cache=False)
