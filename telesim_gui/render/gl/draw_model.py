"""The URDF the OpenGL renderer's world loads: the twin's, each visual mesh its decimated copy (OBJ).

GLScene draws its own decimated triangles and reads only each shape's file name, frame, scale and
colour from PyBullet; yet PyBullet, asked for the visuals, parses every COLLADA file itself and
converts it for TinyRenderer: 2 s of CPU for Baxter's 410k triangles (8-20 s of a start on a
loaded 2-core PC). From an OBJ of the 42k triangles drawn it takes 0.1 s. Only the visual meshes
change, and only in this world: collision shapes, joints, frames, scales and materials are the
twin's own, and the pipeline's and the window's worlds load the assembled URDF as before.

GLScene asks for a stand-in's triangles by its OBJ name; meshes.load_body_meshes answers with the
mesh of the file it stands for, so the picture is the one the original files give, bit for bit.

An entry lives in the user cache folder, keyed by the URDF's text, its mesh files (path, mtime,
size), the budget and FORMAT; its manifest holds a digest of every file in it, and an entry that
does not match it (half written, edited, truncated) is built again, never read.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from telesim_gui.core import paths
from telesim_gui.render.gl.meshes import (
    TriangleMesh,
    load_body_meshes,
    mesh_stamps,
    register_stand_ins,
)

FORMAT = 1  # bump when what is written changes
URDF_NAME = "robot.urdf"
MANIFEST = "manifest.json"


def _visual_meshes(root: ET.Element) -> list[ET.Element]:
    return [mesh for visual in root.iter("visual") for mesh in visual.iter("mesh") if mesh.get("filename")]


def _digest(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()


def _entry_folder(text: str, files: list[str], budget: int) -> Path:
    key = hashlib.sha1(repr((FORMAT, text, budget, mesh_stamps(files))).encode()).hexdigest()[:20]
    return paths.user_cache_dir() / "draw-models" / key


def _read_entry(folder: Path) -> dict[str, str] | None:
    """{stand-in OBJ: the mesh file it stands for}, or None if the entry is absent or not whole."""
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        if manifest.get("format") != FORMAT:
            return None
        for name, digest in manifest["digests"].items():
            if _digest(folder / name) != digest:
                return None
        stand_ins = {str(folder / obj): source for obj, source in manifest["stand_ins"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    return stand_ins


def _write_obj(path: Path, mesh: TriangleMesh) -> None:
    with open(path, "w", encoding="ascii") as fh:
        # %.9g keeps every float32 exactly; PyBullet computes its own normals.
        np.savetxt(fh, mesh.vertices, fmt="v %.9g %.9g %.9g")
        np.savetxt(fh, mesh.faces.astype(np.int64) + 1, fmt="f %d %d %d")


def _build_entry(folder: Path, root: ET.Element, meshes: list[ET.Element], budget: int) -> None:
    """Write the entry into a folder of its own, then move it into place whole."""
    files = [mesh.get("filename") for mesh in meshes]
    body = load_body_meshes(files, budget)
    partial = folder.with_name(f"{folder.name}.{os.getpid()}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    objs: dict[str, str] = {}
    for i, source in enumerate(dict.fromkeys(files)):
        obj = f"mesh{i:03d}.obj"
        _write_obj(partial / obj, body.meshes[source])
        objs[source] = obj
    for mesh in meshes:
        mesh.set("filename", str(folder / objs[mesh.get("filename")]))
    (partial / URDF_NAME).write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
    digests = {name: _digest(partial / name) for name in [URDF_NAME, *objs.values()]}
    manifest = {"format": FORMAT, "digests": digests, "stand_ins": {obj: src for src, obj in objs.items()}}
    (partial / MANIFEST).write_text(json.dumps(manifest, indent=1), encoding="utf-8")
    shutil.rmtree(folder, ignore_errors=True)  # a stale or broken entry of the same key
    try:
        partial.rename(folder)
    except OSError:  # another renderer put its whole entry there first: use that one
        shutil.rmtree(partial, ignore_errors=True)


def drawing_urdf(urdf_path: Path, budget: int) -> Path:
    """The URDF for the drawn world (built on first use), or `urdf_path` itself if it has no
    visual meshes or the cache folder cannot be written. MeshUnavailable if a mesh cannot be read."""
    text = Path(urdf_path).read_text(encoding="utf-8")
    root = ET.fromstring(text)
    meshes = _visual_meshes(root)
    if not meshes:
        return Path(urdf_path)
    folder = _entry_folder(text, [mesh.get("filename") for mesh in meshes], budget)
    stand_ins = _read_entry(folder)
    if stand_ins is None:
        try:
            _build_entry(folder, root, meshes, budget)
        except OSError:
            return Path(urdf_path)  # a read-only or full cache folder: the slow way, same picture
        stand_ins = _read_entry(folder)
        if stand_ins is None:
            return Path(urdf_path)
    register_stand_ins(stand_ins)
    return folder / URDF_NAME
