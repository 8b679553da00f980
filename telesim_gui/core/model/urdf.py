"""A small read-only view of a URDF: links, joints, limits, mesh references.

PyBullet parses URDFs itself but reports neither mesh files it could not find nor the chain
between two links; profile validation and onboarding need both, before anything is loaded.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

MOVABLE = ("revolute", "continuous", "prismatic")


class UrdfError(ValueError):
    """The file is not a URDF we can read (missing, not XML, not a <robot>)."""


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None
    mimic: str | None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE


@dataclass
class UrdfModel:
    path: Path
    name: str
    links: list[str]
    joints: dict[str, UrdfJoint]
    meshes: list[str] = field(default_factory=list)  # filenames exactly as written

    @property
    def root_link(self) -> str:
        children = {j.child for j in self.joints.values()}
        roots = [link for link in self.links if link not in children]
        return roots[0] if roots else self.links[0]

    def parent_joint(self, link: str) -> UrdfJoint | None:
        for joint in self.joints.values():
            if joint.child == link:
                return joint
        return None

    def chain(self, base_link: str, tip_link: str) -> list[UrdfJoint]:
        """Joints from base_link down to tip_link, in order; ValueError if tip is not below base."""
        path: list[UrdfJoint] = []
        link = tip_link
        while link != base_link:
            joint = self.parent_joint(link)
            if joint is None:
                raise ValueError(f"link '{tip_link}' is not below link '{base_link}'")
            path.append(joint)
            link = joint.parent
        return list(reversed(path))

    def movable_chain(self, base_link: str, tip_link: str) -> list[UrdfJoint]:
        return [j for j in self.chain(base_link, tip_link) if j.movable and j.mimic is None]


def _floats(text: str | None, n: int, default: tuple[float, ...]) -> tuple[float, ...]:
    if not text:
        return default
    values = tuple(float(v) for v in text.split())
    if len(values) != n:
        raise UrdfError(f"expected {n} numbers, got '{text}'")
    return values


def _opt_float(el: ET.Element | None, attr: str) -> float | None:
    if el is None or el.get(attr) is None:
        return None
    return float(el.get(attr))


def read_robot_xml(path: Path, kind: str = "URDF", error: type[ValueError] | None = None) -> ET.Element:
    """The <robot> root of a URDF or SRDF file, or one clear error saying what is wrong with it."""
    error = error or UrdfError
    path = Path(path)
    if not path.is_file():
        raise error(f"{kind} file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise error(f"{path.name} is not valid XML ({exc})") from None
    if root.tag != "robot":
        raise error(f"{path.name} has no <robot> root element")
    return root


def parse_urdf(path: Path) -> UrdfModel:
    path = Path(path)
    root = read_robot_xml(path)
    links = [el.get("name") for el in root.findall("link")]
    joints: dict[str, UrdfJoint] = {}
    try:
        for el in root.findall("joint"):
            origin = el.find("origin")
            limit = el.find("limit")
            mimic = el.find("mimic")
            axis = el.find("axis")
            jtype = el.get("type", "fixed")
            lower, upper = _opt_float(limit, "lower"), _opt_float(limit, "upper")
            if jtype == "continuous":
                lower, upper = -math.pi, math.pi
            joints[el.get("name")] = UrdfJoint(
                name=el.get("name"),
                type=jtype,
                parent=el.find("parent").get("link"),
                child=el.find("child").get("link"),
                xyz=_floats(origin.get("xyz") if origin is not None else None, 3, (0.0, 0.0, 0.0)),
                rpy=_floats(origin.get("rpy") if origin is not None else None, 3, (0.0, 0.0, 0.0)),
                axis=_floats(axis.get("xyz") if axis is not None else None, 3, (1.0, 0.0, 0.0)),
                lower=lower,
                upper=upper,
                velocity=_opt_float(limit, "velocity"),
                effort=_opt_float(limit, "effort"),
                mimic=mimic.get("joint") if mimic is not None else None,
            )
    except (AttributeError, ValueError) as exc:
        raise UrdfError(f"{path.name} has a malformed <joint> ({exc})") from None
    meshes = [m.get("filename") for m in root.iter("mesh") if m.get("filename")]
    return UrdfModel(path=path, name=root.get("name", path.stem), links=links, joints=joints, meshes=meshes)


def resolve_package_uri(uri: str, urdf_dir: Path, package_roots: dict[str, Path]) -> Path:
    """Where a mesh reference points: package://, file://, or a path relative to the URDF.

    For a package we do not know, search upwards from the URDF for a folder with that name, as
    ROS would find it in a workspace; URDFs copied out of a ROS package usually sit inside it.
    """
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://"):].partition("/")
        if package in package_roots:
            return package_roots[package] / rest
        for ancestor in [urdf_dir, *urdf_dir.parents]:
            if ancestor.name == package:
                return ancestor / rest
            if (ancestor / package).is_dir():
                return ancestor / package / rest
        return urdf_dir / rest
    if uri.startswith("file://"):
        return Path(uri[len("file://"):])
    path = Path(uri)
    return path if path.is_absolute() else urdf_dir / path
