"""The twin as the rest of the app sees it: one world for the profile, and its state as it changes.

The control side owns this copy; the renderer process mirrors `state_changed` into its own.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.events import Emitter
from telesim_gui.core.twin.transforms import quat_from_rpy, quat_multiply, quat_to_matrix
from telesim_gui.core.twin.world import TwinState, TwinWorld


class TwinSession:
    def __init__(self, loaded: LoadedProfile):
        self.loaded = loaded
        self.world = TwinWorld(loaded.profile, loaded.urdf_path)
        self.state_changed: Emitter[TwinState] = Emitter()

    @property
    def profile(self):
        return self.loaded.profile

    def state(self) -> TwinState:
        return self.world.state()

    def reset_cubes(self) -> None:
        self.world.reset_cubes()
        self.state_changed.emit(self.world.state())

    def show_command(self, q, gripper_position: float, cubes: dict | None = None) -> None:
        """Mirror a released command: the arm and the gripper as the pipeline left them, and the
        cubes where the task's physics has them ("cube:NAME" -> (position, orientation))."""
        self.world.set_arm(q)
        self.world.set_gripper(gripper_position)
        state = self.world.state()
        if cubes:
            state.objects.update(cubes)
        self.state_changed.emit(state)

    def tcp_pose(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Where the twin's TCP is now (the marker in the view)."""
        arm = self.profile.arm
        p, q = self.world.link_pose(arm.tcp_link)
        position = p + quat_to_matrix(q) @ np.array(arm.tcp_offset.xyz)
        return tuple(position), tuple(quat_multiply(q, quat_from_rpy(arm.tcp_offset.rpy)))

    def go_home(self) -> None:
        self.world.set_arm(self.profile.arm.home)
        self.state_changed.emit(self.world.state())

    def close(self) -> None:
        self.world.close()
