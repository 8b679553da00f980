"""The session pieces a driver is built from in the conformance suite: the UR3's profile and its
TCP at home, as the teleoperation session hands them to the registry (DriverContext)."""

from __future__ import annotations

from functools import cache

import numpy as np

from telesim_gui.core.devices.driver import DriverContext

PROFILE = "ur3_t42"  # the built-in profile every test of the project's own uses


@cache
def home_tcp(profile: str = PROFILE) -> tuple[np.ndarray, np.ndarray]:
    """Where the profile's TCP is at home, from the twin's kinematics (as the session finds it).
    Cached: a PyBullet world is built once per process, not once per test."""
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.twin.kinematics import ArmKinematics
    from telesim_gui.core.twin.world import TwinWorld

    loaded = load_profile(profile, deep=False)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    try:
        kin = ArmKinematics(world)
        position, orientation = kin.tcp_pose(kin.home)
        return np.array(position, dtype=float), np.array(orientation, dtype=float)
    finally:
        world.close()


@cache
def _loaded(profile: str):
    from telesim_gui.core.config.registry import load_profile

    return load_profile(profile, deep=False)


def driver_context(profile: str = PROFILE) -> DriverContext:
    """A DriverContext for a device driver outside a session: the profile and its home TCP."""
    return DriverContext(_loaded(profile).profile, home_tcp(profile))
