"""Pick, place, drop, collapse and tower, read from the twin's physics (docs/study-metrics.md).

The rules, per cube:
- **pick**: a held cube rises `LIFT_M` above where it was taken (a grasp let go on the table is
  not a pick);
- after a picked cube is let go, it is judged once it has settled (or at once if it falls off
  the table): **place** if it rests flat on the target square (at most `OVERHANG` of its side
  past the square's edge), or squarely on top of the tower (at most `OVERHANG` past the cube
  below, along either of that cube's faces, in the table plane, the cube below as it stands
  then), else **drop**. Caught again before it settles, it is still the same pick;
- **collapse**: a cube of the tower that was not picked off it leaves its place (half a cube
  down, or half a cube sideways). Cubes that fall within `COLLAPSE_GROUP_S` of each other are
  one collapse; a cube pulled out from under others is a pick, and the cubes above then fall;
- **tower**: every cube stands stacked on the target — counted once until the cubes are reset,
  however often it is then taken apart and rebuilt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.config.task import TaskLayout
from telesim_gui.core.task.physics import CubeState
from telesim_gui.core.twin.transforms import quat_to_matrix

LIFT_M = 0.01
SETTLE_SPEED = 0.02  # m/s
SETTLE_SPIN = 0.3  # rad/s
SETTLE_S = 0.3
COLLAPSE_GROUP_S = 1.5
FLAT_COS = np.cos(np.radians(15.0))  # a face within 15° of level counts as resting flat
OVERHANG = 0.3  # of a cube's side, allowed past the square's edge or the cube below
MOVED = 0.5  # of a cube's side: a tower cube this far from where it was placed has fallen


@dataclass(frozen=True)
class TaskEvent:
    kind: str  # pick | place | drop | collapse | tower
    t: float  # the detector's clock (the pipeline's, s)
    cube: str = ""


@dataclass(frozen=True)
class _Placed:
    name: str
    level: int  # 0 on the table
    xy: tuple[float, float]  # where it came to rest


@dataclass
class _Track:
    held: bool = False
    taken_z: float = 0.0
    picked: bool = False  # picked and not yet placed or dropped
    released_at: float | None = None
    still_since: float | None = None


class TaskEventDetector:
    def __init__(self, task: TaskLayout):
        self.task = task
        self.size = task.cube_size
        self.top = task.table.top_z
        self.target = np.array(task.target.xy, float)
        self.tracks: dict[str, _Track] = {c.name: _Track() for c in task.cubes}
        self.placed: list[_Placed] = []  # the tower, bottom to top
        self.towers = 0
        self.complete = False
        self._collapse_at = -np.inf

    @property
    def pending(self) -> bool:
        """A cube is held or waiting to be judged: the detector needs updates even if all is still."""
        return any(tr.held or tr.released_at is not None for tr in self.tracks.values())

    @property
    def tower(self) -> list[str]:
        """The cubes standing in the tower, bottom to top."""
        return [entry.name for entry in self.placed]

    def reset(self) -> None:
        """The cubes are back on the triangle: nothing held, no tower."""
        self.tracks = {name: _Track() for name in self.tracks}
        self.placed, self.complete = [], False
        self._collapse_at = -np.inf

    # --- geometry -------------------------------------------------------------------------------
    def _level_z(self, level: int) -> float:
        return self.top + self.size / 2 + level * self.size

    def _flat(self, c: CubeState) -> bool:
        # Any face down will do: the world's up, seen in the cube's frame, is close to an axis.
        up_in_cube = quat_to_matrix(c.orientation).T @ np.array([0.0, 0.0, 1.0])
        return float(np.max(np.abs(up_in_cube))) >= FLAT_COS

    def _fits_on_tower(self, c: CubeState, states: dict[str, CubeState]) -> bool:
        level = len(self.placed)
        if level >= len(self.tracks) or abs(c.position[2] - self._level_z(level)) > 0.3 * self.size:
            return False
        if not self._flat(c):
            return False
        xy = np.array(c.position[:2])
        if level == 0:
            reach = (self.task.target_size - self.size) / 2 + OVERHANG * self.size
            return bool(np.all(np.abs(xy - self.target) <= reach))
        return self._overhang(c, states[self.placed[-1].name]) <= OVERHANG * self.size

    @staticmethod
    def _overhang(c: CubeState, below: CubeState) -> float:
        """How far `c` sticks out past the cube below (m): its centre's offset from that cube's,
        in the table plane, along whichever of the cube below's two level faces' normals it is
        largest. Along the faces, not as a distance: a cube 10 mm off along both faces hangs
        10 mm past each, not 14 (and the target square is judged so too)."""
        offset = np.array([c.position[0] - below.position[0], c.position[1] - below.position[1]])
        axes = quat_to_matrix(below.orientation)
        level = sorted(range(3), key=lambda i: abs(axes[2, i]))[:2]  # the two most nearly horizontal
        return max(abs(float(offset @ (axes[:2, i] / max(np.linalg.norm(axes[:2, i]), 1e-12)))) for i in level)

    def _still_in_place(self, entry: _Placed, c: CubeState) -> bool:
        if c.position[2] < self._level_z(entry.level) - MOVED * self.size:
            return False
        return bool(np.linalg.norm(np.array(c.position[:2]) - np.array(entry.xy)) <= MOVED * self.size)

    # --- the update -------------------------------------------------------------------------------
    def update(self, t: float, cubes: list[CubeState]) -> list[TaskEvent]:
        states = {c.name: c for c in cubes}
        events: list[TaskEvent] = []
        for c in cubes:
            events += self._follow(t, c, states)
        events += self._check_tower(t, states)
        return events

    def _follow(self, t: float, c: CubeState, states: dict[str, CubeState]) -> list[TaskEvent]:
        tr = self.tracks[c.name]
        out = []
        if c.held and not tr.held:  # taken (or caught again in the air)
            tr.held, tr.taken_z, tr.released_at = True, c.position[2], None
        elif not c.held and tr.held:
            tr.held = False
            if tr.picked:
                tr.released_at, tr.still_since = t, None
        if tr.held and not tr.picked and c.position[2] - tr.taken_z > LIFT_M:
            tr.picked = True
            # Taken off the tower on purpose: it leaves without a collapse (cubes it held up will
            # then fall, and that is one).
            self.placed = [entry for entry in self.placed if entry.name != c.name]
            out.append(TaskEvent("pick", t, c.name))
        if tr.released_at is not None:
            out += self._judge(t, c, tr, states)
        return out

    def _judge(self, t: float, c: CubeState, tr: _Track, states: dict[str, CubeState]) -> list[TaskEvent]:
        if c.position[2] < self.top - self.size:  # off the table: no need to wait
            tr.picked, tr.released_at = False, None
            return [TaskEvent("drop", t, c.name)]
        if c.speed > SETTLE_SPEED or c.spin > SETTLE_SPIN:
            tr.still_since = None
            return []
        if tr.still_since is None:
            tr.still_since = t
        if t - tr.still_since < SETTLE_S:
            return []
        tr.picked, tr.released_at = False, None
        if self._fits_on_tower(c, states):
            self.placed.append(_Placed(c.name, len(self.placed), (c.position[0], c.position[1])))
            return [TaskEvent("place", t, c.name)]
        return [TaskEvent("drop", t, c.name)]

    def _check_tower(self, t: float, states) -> list[TaskEvent]:
        out = []
        fallen = [i for i, entry in enumerate(self.placed)
                  if not states[entry.name].held and not self._still_in_place(entry, states[entry.name])]
        if fallen:
            self.placed = self.placed[: fallen[0]]  # whatever stood on a fallen cube fell with it
            if t - self._collapse_at > COLLAPSE_GROUP_S:
                out.append(TaskEvent("collapse", t))
            self._collapse_at = t
        if not self.complete and len(self.placed) == len(self.tracks):
            self.complete = True
            self.towers += 1
            out.append(TaskEvent("tower", t))
        return out
