"""The gripper section: which joints move in the twin and how a command maps onto them."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from telesim_gui.core.config.types import Real, Section

GripperKind = Literal["t42", "baxter_electric", "parallel", "none"]
# baxter_interface's holding force when a profile sets none (the driver's DEFAULTS say the same).
BAXTER_HOLDING_FORCE_PCT = 30.0


class GripperJoint(Section):
    """A twin joint driven by the gripper command: `open` at command_min, `closed` at command_max."""

    name: str
    open: Real
    closed: Real
    finger: str = Field("", description="which finger's offset applies (T42: left / right)")


class Gripper(Section):
    kind: GripperKind
    joints: list[GripperJoint] = []
    command_min: Real = 0.0
    command_max: Real = 1.0
    command_unit: Literal["deg", "m", "%", "ratio"] = "ratio"
    force_limit_pct: Real = Field(50.0, gt=0, le=100, description="% of the gripper's maximum force")
    offsets: dict[str, Real] = Field({}, description="per-finger offset, command units")
    velocity_pct: Real | None = Field(None, gt=0, le=100)
    holding_force_pct: Real | None = Field(None, gt=0, le=100)
    dead_zone_pct: Real | None = Field(None, ge=0, le=100)
    # How the twin's grasp slips (telesim_gui/core/task/grasp.py; docs/assistance.md).
    slip: bool = Field(True, description="a held cube slips when the grip is weak for its load and the "
                                         "hand's acceleration; false: carried rigidly until the gripper opens")
    grip_force_n: Real = Field(20.0, gt=0, le=1000, description="the fingers' squeeze at 100 % force, N")
    grip_friction: Real = Field(0.5, gt=0, le=2, description="friction coefficient μ, fingertip on cube")
    grip_safety_factor: Real = Field(1.5, ge=1, le=10, description="the load times this must stay below "
                                                                   "what friction holds")
    grip_pad_radius_m: Real | None = Field(None, gt=0, le=0.05, description="a fingertip pad's effective "
                                           "friction radius, m: how well the pads resist the twist of a "
                                           "pinch off the cube's centre (none: not modelled)")
    pinch_depth_m: Real = Field(0.0, ge=0, le=0.3, description="how far down the approach from the TCP "
                                "the fingertips pinch a cube, m: the grasp planner puts that point, not "
                                "the TCP, over the cube's centre when the approach is tilted")
    # How the squeeze follows the command (docs/assistance.md, "How a grasp slips"): a force-controlled
    # gripper (Baxter's electric one) presses with its set force wherever its position goal is; the
    # T42's position-controlled servos press the fingers only as far as their goal lies past the
    # contact (the tendons and flexures are springs), up to what the torque limit allows.
    squeeze: Literal["force", "position"] = Field("force", description="force: the full squeeze once the "
                                                  "fingers touch; position: it grows with how far past the "
                                                  "contact the command closes")
    squeeze_full_past: Real | None = Field(None, gt=0, le=1, description="squeeze: position only: how far "
                                           "past the contact (a share of the command's span) the command "
                                           "must close for the full force-limited squeeze")

    @model_validator(mode="after")
    def _consistent(self) -> Gripper:
        if self.command_min >= self.command_max:
            raise ValueError(f"command_min ({self.command_min}) must be below command_max ({self.command_max})")
        if self.kind != "none" and not self.joints:
            raise ValueError(f"a '{self.kind}' gripper needs at least one joint")
        if self.squeeze == "position" and self.squeeze_full_past is None:
            raise ValueError("squeeze: position needs squeeze_full_past (the share of the span past the "
                             "contact that gives the full squeeze)")
        if self.squeeze == "force" and self.squeeze_full_past is not None:
            raise ValueError("squeeze_full_past applies only to squeeze: position (this gripper's is force)")
        if self.squeeze == "position" and self.kind == "baxter_electric":
            raise ValueError("a baxter_electric gripper holds with a set force wherever its position goal "
                             "is: its squeeze is force, not position")
        return self

    def squeeze_pct(self, force_limit_pct: float) -> float:
        """The share of `grip_force_n` (%) the fingers squeeze a held object with under a command's
        force limit: the limit; for a gripper with a holding force (Baxter's electric one) the
        lower of the two, as its driver configures the gripper."""
        share = min(max(float(force_limit_pct), 0.0), 100.0)
        holding = self.holding_force_pct
        if holding is None and self.kind == "baxter_electric":
            holding = BAXTER_HOLDING_FORCE_PCT
        return share if holding is None else min(share, holding)

    def squeeze_share(self, command_ratio: float, contact_ratio: float) -> float:
        """The share (0 … 1) of the force-limited squeeze the fingers press a held cube with, the
        command closed to `command_ratio` of its span and the fingers having met the cube at
        `contact_ratio`: 1 for a force gripper; for a position one it grows linearly with how far
        past the contact the command goes, full at `squeeze_full_past` (a spring's pull: the servo
        winds the tendon and bends the flexures until its torque limit stops it)."""
        if self.squeeze != "position":
            return 1.0
        past = (float(command_ratio) - float(contact_ratio)) / float(self.squeeze_full_past)
        return min(max(past, 0.0), 1.0)
