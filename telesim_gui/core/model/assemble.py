"""Build the one URDF file the twin loads: meshes resolved to absolute paths, attachments merged.

example-robot-data writes meshes as package://example-robot-data/...; PyBullet knows no ROS
packages, so each reference is rewritten to a real path here (and a missing file is reported
by name instead of PyBullet printing a warning and drawing nothing). The T42 is its own URDF,
fixed to the UR3's tool0 through a joint written here, so IK and collision see one body.
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from telesim_gui.core import paths
from telesim_gui.core.model.urdf import (
    UrdfError,
    UrdfModel,
    parse_urdf,
    read_robot_xml,
    resolve_package_uri,
)

# Elements a merged attachment keeps; <transmission> and <gazebo> mean nothing to the twin.
_KEPT = ("link", "joint", "material")


@dataclass(frozen=True)
class MountSpec:
    urdf: Path
    parent_link: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass
class AssembledModel:
    urdf_path: Path | None
    model: UrdfModel | None
    missing_meshes: list[tuple[str, str, Path]] = field(default_factory=list)  # (which, uri, path)
    errors: list[tuple[str, str]] = field(default_factory=list)  # (which field, message)


def _package_roots() -> dict[str, Path]:
    roots = {}
    erd = paths.example_robot_data_dir()
    if erd is not None:
        roots["example-robot-data"] = erd
    return roots


def _resolve_meshes(root: ET.Element, urdf_dir: Path, which: str, out: AssembledModel) -> None:
    package_roots = _package_roots()
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename")
        if not uri:
            continue
        path = resolve_package_uri(uri, urdf_dir, package_roots)
        if not path.is_file():
            out.missing_meshes.append((which, uri, path))
        mesh.set("filename", str(path.resolve()))


def assemble(name: str, urdf: Path, mounts: list[MountSpec], cache_dir: Path | None = None) -> AssembledModel:
    out = AssembledModel(urdf_path=None, model=None)
    try:
        root = read_robot_xml(urdf)
    except UrdfError as exc:
        out.errors.append(("model.urdf", str(exc)))
        return out
    _resolve_meshes(root, urdf.parent, "model.urdf", out)
    arm_links = {el.get("name") for el in root.findall("link")}
    for i, mount in enumerate(mounts):
        which = f"model.attachments[{i}]"
        try:
            extra = read_robot_xml(mount.urdf)
        except UrdfError as exc:
            out.errors.append((f"{which}.urdf", str(exc)))
            continue
        if mount.parent_link not in arm_links:
            out.errors.append((f"{which}.parent_link", f"no link '{mount.parent_link}' in the arm's URDF"))
            continue
        _resolve_meshes(extra, mount.urdf.parent, f"{which}.urdf", out)
        child_links = [el.get("name") for el in extra.findall("link")]
        clash = sorted(arm_links.intersection(child_links))
        if clash:
            out.errors.append((f"{which}.urdf", f"link names also in the arm's URDF: {', '.join(clash)}"))
            continue
        children = {j.find("child").get("link") for j in extra.findall("joint") if j.find("child") is not None}
        attach_root = next(link for link in child_links if link not in children)
        for el in extra:
            if el.tag in _KEPT:
                root.append(el)
        joint = ET.SubElement(root, "joint", name=f"{mount.parent_link}__{attach_root}_mount", type="fixed")
        ET.SubElement(joint, "parent", link=mount.parent_link)
        ET.SubElement(joint, "child", link=attach_root)
        ET.SubElement(joint, "origin", xyz=" ".join(map(repr, mount.xyz)), rpy=" ".join(map(repr, mount.rpy)))
        arm_links.update(child_links)
    if out.errors:
        return out
    text = ET.tostring(root, encoding="unicode")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    cache_dir = cache_dir or paths.user_cache_dir() / "models"
    cache_dir.mkdir(parents=True, exist_ok=True)
    target = cache_dir / f"{name}-{digest}.urdf"
    if not target.exists():
        tmp = target.with_suffix(f".tmp{id(out)}")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(target)  # atomic, so two processes assembling at once never see half a file
    out.urdf_path = target
    out.model = parse_urdf(target)
    return out
