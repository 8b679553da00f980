"""The task layout of the TELESIM study: table, three cubes on a triangle, a target square."""

from __future__ import annotations

from pydantic import Field, field_validator, model_validator

from telesim_gui.core.config.types import Positive, Real, Section, Vec2, Vec3


class Table(Section):
    center: Vec3
    size: tuple[Positive, Positive, Positive]

    @property
    def top_z(self) -> float:
        return self.center[2] + self.size[2] / 2


class Cube(Section):
    name: str
    xy: Vec2
    yaw: Real = 0.0


class Target(Section):
    xy: Vec2
    margin: Positive = Field(0.02, description="the square's side is the cube's plus this (m)")


class TaskLayout(Section):
    table: Table
    cube_size: Positive = 0.05
    cube_mass: Positive = 0.03
    cubes: list[Cube]
    target: Target

    @field_validator("cubes")
    @classmethod
    def _named_uniquely(cls, cubes: list[Cube]) -> list[Cube]:
        if not cubes:
            raise ValueError("needs at least one cube")
        names = [c.name for c in cubes]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"cube names must be unique (repeated: {', '.join(dupes)})")
        return cubes

    @model_validator(mode="after")
    def _on_table(self) -> TaskLayout:
        cx, cy, _ = self.table.center
        hx, hy = self.table.size[0] / 2, self.table.size[1] / 2
        half = self.cube_size / 2
        for cube in self.cubes:
            x, y = cube.xy
            if abs(x - cx) > hx - half or abs(y - cy) > hy - half:
                raise ValueError(f"cube '{cube.name}' at {cube.xy} is not on the table")
        x, y = self.target.xy
        if abs(x - cx) > hx or abs(y - cy) > hy:
            raise ValueError(f"the target at {self.target.xy} is not on the table")
        return self

    @property
    def target_size(self) -> float:
        return self.cube_size + self.target.margin

    def cube_position(self, cube: Cube) -> tuple[float, float, float]:
        """Where a cube rests on the table top (its centre)."""
        return (cube.xy[0], cube.xy[1], self.table.top_z + self.cube_size / 2)
