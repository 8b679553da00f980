"""The tower as the autopilot sees it (issue 17): how many cubes stand stacked on the target, read
from the twin's cube poses as a person reads it off the scene, so that a cube is set down on the
tower that stands, not at the height the autopilot's own count of cubes taken says (after a drop,
or a cube knocked off, that count is a cube too high and the cube was let go in the air); and
where the hand heads once it has let a cube go."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np


def standing(task, names: Iterable[str], cube_pose: Callable, carried: str = "") -> int:
    """The cubes standing stacked on `task`'s target now (`carried` left out): level k is taken
    when a cube over the target (its centre within half a side of the target's) rests within half
    a side of that level's height; counted up from the table until a level is empty."""
    size, target = task.cube_size, np.asarray(task.target.xy, float)
    names = [name for name in names if name != carried]
    heights = [z for x, y, z in (np.asarray(cube_pose(name)[0], float) for name in names)
               if np.hypot(x - target[0], y - target[1]) < size / 2]
    level = 0
    while level < len(names) and any(abs(z - (task.table.top_z + size / 2 + level * size)) < size / 2 for z in heights):
        level += 1
    return level


def heading(task, order: list[str], taken: int, cube_pose: Callable) -> np.ndarray:
    """Where the hand heads after setting down the `taken`-th cube of `order`: the next cube,
    where it is now; after the last, the first cube's own spot, where the reset will put it."""
    if taken < len(order):
        return np.asarray(cube_pose(order[taken])[0], float)
    return np.asarray(task.cube_position(next(c for c in task.cubes if c.name == order[0])), float)
