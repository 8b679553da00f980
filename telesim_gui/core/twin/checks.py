"""Profile checks that need the twin itself: the task positions must be within the arm's reach."""

from __future__ import annotations

from telesim_gui.core.config.problems import Problem
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.reach import reach_spot, task_spots
from telesim_gui.core.twin.world import TwinWorld


def reach_problems(loaded, file: str) -> list[Problem]:
    problems = []
    with TwinWorld(loaded.profile, loaded.urdf_path) as world:
        kin = ArmKinematics(world)
        for field, position in task_spots(loaded.profile):
            spot = reach_spot(kin, field, position)
            if not spot.reachable:
                where = ", ".join(f"{v:.3f}" for v in position)
                problems.append(Problem(file, field, f"({where}) is out of the arm's reach "
                                                     f"(closest the TCP gets: {spot.error_mm:.0f} mm away)"))
    return problems
