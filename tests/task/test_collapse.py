"""Towers that fall in the twin's physics, and what the detector makes of it (issue 17).

test_detector.py plays stories of cube states written by hand; here the cubes are the task
physics' own: a tower is built in it, then knocked by a body swept through it, or taken apart,
and the detector reads the cubes as the task twin does (60 times a simulated second). The cubes
are carried by resetting their pose each step and flagged held while carried (the grasp's own
model, grasp.py, carries them the same way); the knocking body is a static box moved step by
step, as the hand's bodies are (hand.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.detector import TaskEventDetector
from telesim_gui.core.task.physics import PHYSICS_HZ, CubeState, TaskPhysics
from telesim_gui.core.twin.bullet import p

DETECT_EVERY = int(PHYSICS_HZ / 60)  # the task twin's detection rate, in physics steps


class Bench:
    """A task physics and a detector; cubes carried by hand, a box to knock them with."""

    def __init__(self, physics: TaskPhysics, task):
        self.physics, self.task = physics, task
        self.size, self.top = task.cube_size, task.table.top_z
        self.target = np.array(task.target.xy, float)
        self.det = TaskEventDetector(task)
        self.events = []
        self.held: str | None = None
        half = [0.005, 0.02, 0.015]  # a finger's size: 1 × 4 × 3 cm
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=physics.cid)
        self.box = p.createMultiBody(0, shape, -1, [0, 0, 2.0], physicsClientId=physics.cid)

    def close(self) -> None:
        p.removeBody(self.box, physicsClientId=self.physics.cid)

    def level_z(self, level: int) -> float:
        return self.top + self.size / 2 + level * self.size

    def pos(self, name: str) -> np.ndarray:
        return np.array(p.getBasePositionAndOrientation(self.physics.cubes[name], physicsClientId=self.physics.cid)[0])

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.physics.step()
            if self.physics.steps % DETECT_EVERY == 0:
                states = [CubeState(c.name, c.position, c.orientation, c.speed, c.spin, c.name == self.held)
                          for c in self.physics.cube_states()]
                self.events += self.det.update(self.physics.t, states)

    def kinds(self, since: int = 0) -> list[tuple[str, str]]:
        return [(e.kind, e.cube) for e in self.events[since:]]

    def carry(self, name: str, to, seconds: float = 0.6) -> None:
        """Held: up 8 cm, across, and down to `to`, in straight lines (then still held)."""
        start = self.pos(name)
        end = np.asarray(to, float)
        high = max(start[2], end[2]) + 0.08
        legs = [(start, [*start[:2], high]), ([*start[:2], high], [*end[:2], high]), ([*end[:2], high], end)]
        self.held = name
        n = int(seconds * PHYSICS_HZ / 3)
        for a, b in legs:
            a, b = np.asarray(a, float), np.asarray(b, float)
            for i in range(1, n + 1):
                self.physics.place_cube(name, a + (b - a) * i / n)
                self.step()

    def let_go(self, settle_s: float = 1.0) -> None:
        self.held = None
        self.step(int(settle_s * PHYSICS_HZ))

    def stack(self, names: list[str]) -> None:
        """Each cube carried onto the tower and let go 2 mm above its place."""
        x, y = self.target
        for level, name in enumerate(names):
            self.carry(name, (x, y, self.level_z(level) + 0.002))
            self.let_go()

    def sweep(self, z: float, travel: float, speed: float) -> None:
        """The box swept along +x through the tower's axis at height z (its centre), from just
        clear of the cubes, then taken away."""
        x0 = self.target[0] - self.size / 2 - 0.012
        n = max(int(travel / speed * PHYSICS_HZ), 1)
        for i in range(1, n + 1):
            p.resetBasePositionAndOrientation(self.box, [x0 + travel * i / n, self.target[1], z], [0, 0, 0, 1],
                                              physicsClientId=self.physics.cid)
            self.step()
        p.resetBasePositionAndOrientation(self.box, [0, 0, 2.0], [0, 0, 0, 1], physicsClientId=self.physics.cid)


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def physics_task(request):
    loaded = load_profile(request.param, deep=False)
    physics = TaskPhysics(loaded)
    physics.advance(0.0, loaded.profile.arm.home, loaded.profile.gripper.command_min)
    yield physics, loaded.profile.task
    physics.close()


@pytest.fixture
def bench(physics_task):
    physics, task = physics_task
    physics.reset_cubes()
    bench = Bench(physics, task)
    yield bench
    bench.close()


def _names(bench: Bench) -> list[str]:
    return [c.name for c in bench.task.cubes]


def test_a_tower_built_in_the_physics_is_three_places_and_a_tower(bench):
    names = _names(bench)
    bench.stack(names)
    assert bench.kinds() == [("pick", names[0]), ("place", names[0]), ("pick", names[1]), ("place", names[1]),
                             ("pick", names[2]), ("place", names[2]), ("tower", "")]
    assert bench.det.tower == names


def _standing(bench: Bench, names: list[str]) -> list[str]:
    """The cubes the physics has standing stacked on the target, bottom up (a fifth of a side
    from their place at most)."""
    out = []
    for level, name in enumerate(names):
        at = bench.pos(name)
        if np.linalg.norm(at[:2] - bench.target) > 0.2 * bench.size or abs(at[2] - bench.level_z(level)) > 0.2 * bench.size:
            break
        out.append(name)
    return out


@pytest.mark.parametrize("speed", [0.05, 0.2])
def test_the_top_cube_swept_off_is_one_collapse(bench, speed):
    names = _names(bench)
    bench.stack(names)
    before = len(bench.events)
    bench.sweep(bench.level_z(2) + 0.25 * bench.size, travel=2 * bench.size, speed=speed)
    bench.step(int(1.5 * PHYSICS_HZ))
    assert bench.kinds(before) == [("collapse", "")]
    assert bench.pos(names[2])[2] < bench.level_z(1)  # it fell (and maybe took others with it)
    # What the detector still counts as the tower is what stands, and nothing above a fallen cube.
    assert names[2] not in bench.det.tower
    assert bench.det.tower == _standing(bench, names)


def test_the_bottom_cube_swept_out_brings_the_tower_down_as_one_collapse(bench):
    names = _names(bench)
    bench.stack(names)
    before = len(bench.events)
    bench.sweep(bench.level_z(0), travel=3 * bench.size, speed=0.3)
    bench.step(int(2.0 * PHYSICS_HZ))
    assert bench.kinds(before) == [("collapse", "")]
    assert bench.det.tower == []


def test_the_top_cube_picked_off_is_a_pick_and_the_tower_stands(bench):
    names = _names(bench)
    bench.stack(names)
    before = len(bench.events)
    x, y = bench.target
    bench.carry(names[2], (x + 0.12, y, bench.level_z(0) + 0.002))  # taken off, set down beside the target
    bench.let_go()
    assert bench.kinds(before) == [("pick", names[2]), ("drop", names[2])]
    assert bench.det.tower == names[:2]
    for level, name in enumerate(names[:2]):  # the cubes below did not move
        assert bench.pos(name) == pytest.approx([x, y, bench.level_z(level)], abs=2e-3)


def test_a_cube_nudged_on_the_tower_but_not_off_is_no_collapse(bench):
    names = _names(bench)
    bench.stack(names)
    before = len(bench.events)
    # The box's face goes 5 mm into the top cube's side: it slides that far on the one below.
    bench.sweep(bench.level_z(2) + 0.25 * bench.size, travel=0.012 + 0.005, speed=0.05)
    bench.step(int(1.0 * PHYSICS_HZ))
    moved = bench.pos(names[2])[0] - bench.target[0]
    assert 0.002 < moved < 0.5 * bench.size
    assert bench.kinds(before) == []
    assert bench.det.tower == names


def test_a_cube_sent_sliding_on_the_one_below_slides_as_on_wood(bench):
    # Coulomb: v² / (2 μ g) = 9 mm at 0.3 m/s for μ = 0.5 (cube on cube 1.0 stopped it in 0.5 mm).
    names = _names(bench)
    bench.stack(names[:2])
    before = bench.pos(names[1])
    p.resetBaseVelocity(bench.physics.cubes[names[1]], (0.3, 0.0, 0.0), (0, 0, 0), physicsClientId=bench.physics.cid)
    bench.step(int(1.0 * PHYSICS_HZ))
    slid = bench.pos(names[1]) - before
    assert 0.005 < slid[0] < 0.015 and abs(slid[2]) < 1e-3
    assert bench.pos(names[0]) == pytest.approx([*bench.target, bench.level_z(0)], abs=1e-3)  # the one below stays
