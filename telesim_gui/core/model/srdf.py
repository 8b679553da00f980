"""The link pairs a robot's SRDF declares that never need checking (MoveIt's allowed-collision
matrix): adjacent covers, links that can never meet. Baxter's ships with example-robot-data.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from telesim_gui.core import paths
from telesim_gui.core.model.urdf import read_robot_xml


class SrdfError(ValueError):
    pass


@cache
def _read(path: Path) -> frozenset[frozenset[str]]:
    root = read_robot_xml(path, "SRDF", SrdfError)
    return frozenset(frozenset((el.get("link1"), el.get("link2"))) for el in root.iter("disable_collisions")
                     if el.get("link1") and el.get("link2"))


def disabled_pairs(profile, profile_dir: Path | None) -> frozenset[frozenset[str]]:
    """Pairs of link names never to check, from the profile's `model.srdf` (none without one)."""
    if not profile.model.srdf:
        return frozenset()
    return _read(paths.resolve_model_path(profile.model.srdf, profile_dir))
