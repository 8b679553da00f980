"""One line per problem, naming the file and the field: what validation hands to people."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Problem:
    file: str
    field: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}: {self.field}" if self.field else self.file
        return f"{where}: {self.message}"

    def to_dict(self) -> dict[str, str]:
        return {"file": self.file, "field": self.field, "message": self.message}


class ProfileInvalid(Exception):
    """A profile failed to load; `problems` holds every line to show, in file order.

    `readable` is the file as far as it validates with its faults set aside (loader.readable_part):
    the checks that come after structure run on it, so one pass reports the faults of both.
    """

    def __init__(self, problems: list[Problem], readable: Any = None):
        self.problems = problems
        self.readable = readable
        super().__init__("\n".join(str(p) for p in problems))


def display_path(path: Path | str) -> str:
    """A path as short as it can be while still being findable: relative to the cwd when inside it."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def problem_file(path: Path | str, variant: str | None = None) -> str:
    """A profile file as its problems name it: 'robots/baxter.yaml [variant left]'."""
    return display_path(path) + (f" [variant {variant}]" if variant else "")
