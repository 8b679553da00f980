"""The task layout of the TELESIM study: table, three cubes on a triangle, a target square."""

from __future__ import annotations

from pydantic import Field, field_validator

from telesim_gui.core.config.types import Positive, Real, Section, Vec2, Vec3, unique_or_raise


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
        unique_or_raise((c.name for c in cubes), "cube names")
        return cubes

    def off_table(self) -> list[tuple[str, str]]:
        """(field, message) for each cube or target not resting fully on the table top."""
        cx, cy, _ = self.table.center
        hx, hy = self.table.size[0] / 2, self.table.size[1] / 2
        out = []
        half = self.cube_size / 2
        for i, cube in enumerate(self.cubes):
            x, y = cube.xy
            if abs(x - cx) > hx - half or abs(y - cy) > hy - half:
                out.append((f"task.cubes[{i}] ({cube.name}).xy", f"{list(cube.xy)} is not on the table"))
        half = self.target_size / 2
        x, y = self.target.xy
        if abs(x - cx) > hx - half or abs(y - cy) > hy - half:
            out.append(("task.target.xy", f"{list(self.target.xy)} is not on the table"))
        return out

    @property
    def target_size(self) -> float:
        return self.cube_size + self.target.margin

    def cube_position(self, cube: Cube) -> tuple[float, float, float]:
        """Where a cube rests on the table top (its centre)."""
        return (cube.xy[0], cube.xy[1], self.table.top_z + self.cube_size / 2)
