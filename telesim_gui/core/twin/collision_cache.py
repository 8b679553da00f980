"""The collision model's sampled set-up, kept on disk: which link pairs can meet, and how far each
link moves per radian of each arm joint.

Sampling them takes Baxter 54 000 distance queries, over a second of CPU at every pipeline start
(three on a loaded 2-core PC), and gives the same answer every time for the same robot: the
sampling is seeded. An entry is keyed by everything the answer depends on — the URDF's text, its
mesh files (path, mtime, size), the profile's model, arm and gripper, the SRDF's pairs, the
arm's limits and home, the starting joint positions, the sample count, PyBullet's version and the
source of the code that samples — so any change samples again. An entry that cannot be read
whole, or does not have the shape written, is sampled again, never trusted.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np

from telesim_gui.core import paths
from telesim_gui.core.twin.bullet import p

FORMAT = 1  # bump when what is stored changes
_CODE = [Path(__file__).with_name(name) for name in ("collision.py", "gripper_geometry.py", "collision_cache.py")]


def _mesh_stamps(urdf_text: str) -> list:
    stamps = []
    for name in sorted(set(re.findall(r'filename="([^"]+)"', urdf_text))):
        try:
            stat = Path(name).stat()
            stamps.append((name, stat.st_mtime_ns, stat.st_size))
        except OSError:
            stamps.append((name, None, None))
    return stamps


def setup_key(model, samples: int) -> str | None:
    """The key of a CollisionModel's set-up, or None when its world's URDF is not known."""
    world, kin = model.world, model.kin
    urdf = getattr(world, "urdf_path", None)
    if urdf is None:
        return None
    try:
        text = Path(urdf).read_text(encoding="utf-8")
        code = [path.read_bytes() for path in _CODE]
    except OSError:
        return None
    profile = world.profile
    parts = (FORMAT, p.getAPIVersion(), [hashlib.sha1(c).hexdigest() for c in code], text, _mesh_stamps(text),
             repr(profile.model), repr(profile.arm), repr(profile.gripper),
             sorted(sorted(pair) for pair in model.disabled), samples,
             np.asarray(kin.lower).tolist(), np.asarray(kin.upper).tolist(), np.asarray(kin.home).tolist(),
             list(world.arm_indices), sorted(world.state().joints.items()))
    return hashlib.sha1(repr(parts).encode()).hexdigest()[:24]


def _file(key: str) -> Path:
    return paths.user_cache_dir() / "collision" / f"{key}.json"


def read_setup(key: str, links: set[int], joints: int):
    """(pairs, excluded at home, reach per link) stored under `key`, or None if there is no whole
    entry for this robot (links: the robot's geometric links; joints: how many arm joints)."""
    try:
        data = json.loads(_file(key).read_text(encoding="utf-8"))
        if data["format"] != FORMAT or data["key"] != key:
            return None
        pairs = [(int(a), int(b)) for a, b in data["pairs"]]
        excluded = [(int(a), int(b)) for a, b in data["excluded_at_home"]]
        reach = {int(link): np.array(row, dtype=float) for link, row in data["reach"].items()}
    except (OSError, ValueError, KeyError, TypeError):
        return None
    named = {link for pair in pairs + excluded for link in pair}
    if not named <= links or set(reach) != links or any(row.shape != (joints,) for row in reach.values()):
        return None
    return pairs, excluded, reach


def write_setup(key: str, pairs, excluded, reach) -> None:
    data = {"format": FORMAT, "key": key, "pairs": [list(pr) for pr in pairs],
            "excluded_at_home": [list(pr) for pr in excluded],
            "reach": {str(link): row.tolist() for link, row in reach.items()}}
    path = _file(key)
    partial = path.with_name(f"{path.stem}.{os.getpid()}.partial")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial.write_text(json.dumps(data), encoding="utf-8")
        partial.replace(path)  # whole or not at all, with two pipelines starting at once
    except OSError:
        pass  # a read-only cache folder costs the next start its time, not this one its safety
