"""A module-scoped twin of one built-in robot profile, shared by the tests that check the twin's
own kinematics against PyBullet's (`yield from profile_world(name)` in a fixture)."""

from __future__ import annotations

from collections.abc import Iterator

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.twin.world import TwinWorld


def profile_world(profile_name: str) -> Iterator[TwinWorld]:
    """The twin of `profile_name` (the profile read without its deep checks), closed afterwards."""
    loaded = load_profile(profile_name, deep=False)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    try:
        yield world
    finally:
        world.close()
