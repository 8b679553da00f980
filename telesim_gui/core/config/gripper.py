"""The gripper section: which joints move in the twin and how a command maps onto them."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from telesim_gui.core.config.types import Real, Section

GripperKind = Literal["t42", "baxter_electric", "parallel", "none"]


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

    @model_validator(mode="after")
    def _consistent(self) -> Gripper:
        if self.command_min >= self.command_max:
            raise ValueError(f"command_min ({self.command_min}) must be below command_max ({self.command_max})")
        if self.kind != "none" and not self.joints:
            raise ValueError(f"a '{self.kind}' gripper needs at least one joint")
        return self
