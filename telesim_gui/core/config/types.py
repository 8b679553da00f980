"""Small geometric value types shared by every profile section."""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


Real = Annotated[float, AfterValidator(_finite)]
Vec2 = tuple[Real, Real]
Vec3 = tuple[Real, Real, Real]
Quat = tuple[Real, Real, Real, Real]
Positive = Annotated[Real, Field(gt=0)]
NonNegative = Annotated[Real, Field(ge=0)]


def unique_or_raise(names, what: str) -> None:
    """ValueError naming every repeated name: one rule for cubes, conditions, questionnaire items."""
    names = list(names)
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"{what} must be unique (repeated: {', '.join(repeated)})")


class Section(BaseModel):
    """Every profile section rejects unknown keys: a typo must not silently fall back to a default."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=False)


class Pose(Section):
    """A rigid transform written as URDF writes them: translation, then roll-pitch-yaw (rad)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


class Box(Section):
    name: str
    center: Vec3
    size: tuple[Positive, Positive, Positive]
    rpy: Vec3 = (0.0, 0.0, 0.0)


class AxisAlignedBox(Section):
    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> AxisAlignedBox:
        for axis, lo, hi in zip("xyz", self.min, self.max, strict=True):
            if lo >= hi:
                raise ValueError(f"min.{axis} ({lo}) must be below max.{axis} ({hi})")
        return self

    def contains(self, point, tol: float = 0.0) -> bool:
        return all(lo - tol <= v <= hi + tol for v, lo, hi in zip(point, self.min, self.max, strict=True))
