"""From a `--source` string to a pose source (shared/specs/interfaces.md)."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.replay_source import ReplaySource
from telesim_gui.core.devices.udp_source import UdpPoseSource, parse_source_url
from telesim_gui.core.motion.scripts import SCRIPTS, ScriptedSource


def outward_direction(base_xy, tcp) -> np.ndarray:
    """Horizontal unit vector from the robot's base to its TCP: 'away from the robot'."""
    d = np.array([tcp[0] - base_xy[0], tcp[1] - base_xy[1], 0.0])
    n = np.linalg.norm(d)
    return d / n if n > 1e-6 else np.array([1.0, 0.0, 0.0])


def open_source(spec: str, profile, home_tcp: tuple[np.ndarray, np.ndarray]) -> PoseSource:
    """A pose source for `spec`; ValueError with a message for people if it is not one."""
    if spec.startswith("script:"):
        name = spec.split(":", 1)[1]
        if name not in SCRIPTS:
            raise ValueError(f"--source: unknown script '{name}' (built-in: {', '.join(SCRIPTS)})")
        return ScriptedSource(name, home_tcp[0], home_tcp[1], outward_direction(profile.model.base.xyz, home_tcp[0]))
    if spec.startswith("udp://"):
        return UdpPoseSource(**parse_source_url(spec))
    if spec.startswith("replay:"):
        path = spec.split(":", 1)[1]
        if not path:
            raise ValueError("--source: replay: needs a recording, e.g. replay:session.mcap")
        return ReplaySource(path)  # RecordingUnreadable is a ValueError with the file's name
    raise ValueError(f"--source: '{spec}' is not a source this build has "
                     "(use script:NAME, udp://HOST:PORT?id=ID or replay:FILE)")
