"""Can the arm reach the task? Reach radius, and each cube and the target with the gripper down.

Used by profile validation (every task position must be reachable somehow) and by `robot check`
(which positions are reachable with the gripper pointing straight down, as the study's front cube
deliberately is not).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.kinematics import DOWN, ArmKinematics

POSITION_TOL = 0.005  # m
DOWN_TOL = np.radians(5.0)


@dataclass(frozen=True)
class SpotReach:
    name: str
    position: tuple[float, float, float]
    reachable: bool  # some orientation puts the TCP there
    pointing_down: bool  # the TCP gets there with its approach axis straight down
    error_mm: float  # best position error found (any orientation)


def _seeds(kin: ArmKinematics, count: int, rng: np.random.Generator):
    yield kin.home
    for _ in range(count):
        yield rng.uniform(kin.lower, kin.upper)


def reach_spot(kin: ArmKinematics, name: str, position, *, seeds: int = 6) -> SpotReach:
    rng = np.random.default_rng(7)
    best = np.inf
    for seed in _seeds(kin, seeds, rng):
        res = kin.solve(position, approach=DOWN, seed=seed)
        if res.position_error < POSITION_TOL and res.angle_error < DOWN_TOL:
            return SpotReach(name, tuple(position), True, True, res.position_error * 1000)
        best = min(best, res.position_error)
    for seed in _seeds(kin, seeds, rng):
        res = kin.solve(position, seed=seed)
        best = min(best, res.position_error)
        if res.position_error < POSITION_TOL:
            break
    return SpotReach(name, tuple(position), bool(best < POSITION_TOL), False, float(best * 1000))


def task_spots(profile) -> list[tuple[str, tuple[float, float, float]]]:
    """Where the TCP must go: each cube's centre, a cube on the target, and the third on the tower."""
    task = profile.task
    spots = [(f"task.cubes[{i}] ({c.name})", task.cube_position(c)) for i, c in enumerate(task.cubes)]
    tx, ty = task.target.xy
    base_z = task.table.top_z + task.cube_size / 2
    spots.append(("task.target", (tx, ty, base_z)))
    levels = max(len(task.cubes), 1)
    spots.append((f"task.target (tower of {levels})", (tx, ty, base_z + (levels - 1) * task.cube_size)))
    return spots


def reach_radius(kin: ArmKinematics, samples: int = 3000) -> float:
    """Farthest the TCP gets from the first joint, over random configurations inside the limits."""
    rng = np.random.default_rng(11)
    first = kin.world.joint_index[kin.world.profile.arm.joints[0].name]
    # The first joint's child link has its frame on that joint's axis: the shoulder.
    shoulder = next(link for link, index in kin.world.link_index.items() if index == first)
    origin_pos, _ = kin.world.link_pose(shoulder)
    best = 0.0
    for _ in range(samples):
        pos, _ = kin.tcp_pose(rng.uniform(kin.lower, kin.upper))
        best = max(best, float(np.linalg.norm(pos - origin_pos)))
    kin.world.set_arm(kin.home)
    return best
