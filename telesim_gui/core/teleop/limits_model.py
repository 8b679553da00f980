"""The live safety and gripper settings the panels edit: one model, observed by every panel.

Each edit builds a whole new profile and validates it with the profile schema (the same rules
as a file on disk, field paths included); a valid one goes to the running pipeline at once, a
bad one changes nothing and says why, and which part it was about (the safety or the gripper:
each has a panel of its own). Saving to disk is the limits dialog's job.
"""

from __future__ import annotations

from collections.abc import Callable

from pydantic import ValidationError

from telesim_gui.core.config.loader import problems_from_validation
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.events import Emitter
from telesim_gui.core.teleop.status import LimitsResult, edited_part


class LimitsModel:
    def __init__(self, profile: RobotProfile, apply: Callable[[RobotProfile], None]):
        """`apply(profile)`: hands a validated profile to the pipeline (TeleopController posts it)."""
        self.profile = profile
        self._apply = apply
        self.changed: Emitter[RobotProfile] = Emitter()
        self.rejected: Emitter[LimitsResult] = Emitter()  # never applied; .running is the profile kept

    def _edit(self, mutate: Callable[[dict], None]) -> bool:
        raw = self.profile.model_dump(mode="python")
        mutate(raw)
        try:
            candidate = RobotProfile.model_validate(raw)
        except ValidationError as exc:
            message = "; ".join(f"{p.field}: {p.message}" for p in problems_from_validation(exc, raw, "edit"))
            part = edited_part(self.profile.model_dump(mode="python"), raw)
            self.rejected.emit(LimitsResult(False, message, self.profile, part))
            return False
        self.profile = candidate
        self._apply(candidate)
        self.changed.emit(candidate)
        return True

    def revert_to(self, refused: LimitsResult) -> None:
        """The pipeline refused an edit (e.g. the arm is outside new limits): show what runs
        (`refused.running`), and say why."""
        self.profile = refused.running
        self.changed.emit(refused.running)
        self.rejected.emit(refused)

    def replace(self, profile: RobotProfile) -> None:
        """A whole validated profile (saved by the limits dialog): apply it as it is."""
        self.profile = profile
        self._apply(profile)
        self.changed.emit(profile)

    # --- safety planes ---
    def add_plane(self, name: str, point, normal, slow_band: float = 0.05) -> bool:
        plane = {"name": name, "point": tuple(point), "normal": tuple(normal), "slow_band": slow_band, "enabled": True}
        return self._edit(lambda raw: raw["safety"]["planes"].append(plane))

    def update_plane(self, index: int, **fields) -> bool:
        def mutate(raw):
            raw["safety"]["planes"][index].update(fields)
        return self._edit(mutate)

    def set_plane_enabled(self, index: int, on: bool) -> bool:
        return self.update_plane(index, enabled=bool(on))

    def remove_plane(self, index: int) -> bool:
        return self._edit(lambda raw: raw["safety"]["planes"].pop(index))

    # --- margins and caps ---
    def set_joint_margin(self, rad: float) -> bool:
        return self._edit(lambda raw: raw["safety"].update(joint_margin=rad))

    def set_speed_scale(self, scale: float) -> bool:
        return self._edit(lambda raw: raw["safety"].update(speed_scale=scale))

    def set_joint_velocity_cap(self, index: int, rad_s: float) -> bool:
        return self._edit(lambda raw: raw["arm"]["joints"][index].update(velocity=rad_s))

    def set_workspace(self, lo, hi) -> bool:
        return self._edit(lambda raw: raw["safety"].update(workspace={"min": tuple(lo), "max": tuple(hi)}))

    # --- gripper ---
    def set_force_limit(self, pct: float) -> bool:
        return self._edit(lambda raw: raw["gripper"].update(force_limit_pct=pct))

    def set_gripper_range(self, command_min: float, command_max: float) -> bool:
        return self._edit(lambda raw: raw["gripper"].update(command_min=command_min, command_max=command_max))

    def set_finger_offset(self, finger: str, offset: float) -> bool:
        def mutate(raw):
            raw["gripper"].setdefault("offsets", {})[finger] = offset
        return self._edit(mutate)
