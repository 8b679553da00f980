"""Profile checks that need the twin itself: the task within reach, the cube fitting the gripper."""

from __future__ import annotations

from telesim_gui.core.config.problems import Problem
from telesim_gui.core.twin.gripper_geometry import largest_cube_between_fingers
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.reach import reach_spot, task_spots
from telesim_gui.core.twin.world import TwinWorld

FIT_CLEARANCE = 0.004  # m in all, between cube and open fingers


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
        problems += cube_fit_problems(world, kin, file)
    return problems


def cube_fit_problems(world, kin, file: str) -> list[Problem]:
    """The cube must fit between the open fingers with some clearance, or no pick is possible."""
    fit = largest_cube_between_fingers(world, kin.tcp_pose(kin.home))
    size = world.profile.task.cube_size
    if fit is None or size <= fit - FIT_CLEARANCE:
        return []
    return [Problem(file, "task.cube_size", f"a {size * 1000:.0f} mm cube does not fit in the open gripper "
                                            f"({fit * 1000:.1f} mm between the fingers; leave {FIT_CLEARANCE * 1000:.0f} mm)")]
