"""The autopilot sets each cube on the tower as it stands in the twin, not at the height its own
count of cubes taken says (issue 17): after a drop, or a cube knocked off, that count is a cube
too high, and the cube was let go in the air above the tower."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.autopilot import RELEASE_GAP_M, RETAKES_PER_TOWER
from telesim_gui.core.task.headless import build_autopilot
from telesim_gui.core.task.operator_placing import SET_DOWN
from telesim_gui.core.task.task_twin import TaskTwin


@pytest.fixture(scope="module")
def rig():
    loaded = load_profile("ur3_t42", deep=False)
    task = TaskTwin(loaded)
    home_q = task.physics.arm_q.copy()
    pilot, world = build_autopilot(loaded, task, task.tcp_pose(), lambda: None, lambda: home_q)
    yield loaded.profile.task, task, pilot
    world.close()
    task.close()


def _stand(layout, twin: TaskTwin, names: list[str]) -> None:
    """Every cube on its triangle vertex, then `names` stacked on the target, bottom first."""
    twin.reset_now()
    x, y = layout.target.xy
    for level, name in enumerate(names):
        twin.place_cube(name, (x, y, layout.table.top_z + layout.cube_size * (level + 0.5)))


def _plan_cube(pilot, k: int, retakes: int = RETAKES_PER_TOWER):
    """The steps the autopilot plans for the k-th cube of its order, its count at k (`retakes`
    already made this round: by default all, so a cube missing from the tower is not taken again)."""
    pilot._steps, pilot._step, pilot._level, pilot._retakes = [], None, k, retakes
    pilot._plan_next()
    moves = {s.purpose: s for s in pilot._steps if s.kind == "move" and s.purpose}
    grasp = [s for s in pilot._steps if s.kind == "move"][1]  # above the cube, then the grasp
    return moves[SET_DOWN], grasp


def test_the_third_cube_goes_on_the_tower_that_stands_not_on_the_one_counted(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    _stand(layout, twin, [first])  # the second cube was taken and dropped: it lies where it was
    assert pilot.standing(third) == 1
    release, grasp = _plan_cube(pilot, 2)
    assert release.level == 1
    # Taken from the table and set down one cube up: the TCP goes that much higher, as the cube does.
    assert release.pose[0][2] - grasp.pose[0][2] == pytest.approx(layout.cube_size + RELEASE_GAP_M, abs=1e-9)


def test_a_tower_as_counted_is_built_as_before(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    _stand(layout, twin, [first, second])
    release, grasp = _plan_cube(pilot, 2)
    assert release.level == 2
    assert release.pose[0][2] - grasp.pose[0][2] == pytest.approx(2 * layout.cube_size + RELEASE_GAP_M, abs=1e-9)


def test_a_cube_knocked_off_after_the_plan_lowers_the_set_down_when_it_begins(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    _stand(layout, twin, [first, second])
    release, _ = _plan_cube(pilot, 2)
    planned = release.pose[0].copy()
    x, y = layout.target.xy
    twin.place_cube(second, (x + 0.15, y, layout.table.top_z + layout.cube_size / 2))  # knocked off, on the table
    pilot._begin(release, 0.0)
    assert release.level == 1
    assert release.pose[0] == pytest.approx(planned - [0.0, 0.0, layout.cube_size], abs=1e-12)
    # Never higher than planned: a cube put back on the tower meanwhile does not lift it again.
    twin.place_cube(second, (x, y, layout.table.top_z + 1.5 * layout.cube_size))
    pilot._begin(release, 0.0)
    assert release.level == 1


def test_cubes_beside_the_target_or_in_the_air_are_not_the_tower(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    s, top = layout.cube_size, layout.table.top_z
    x, y = layout.target.xy
    _stand(layout, twin, [])
    twin.place_cube(first, (x + 0.6 * s, y, top + s / 2))  # more than half a side off the target's centre
    assert pilot.standing(third) == 0
    twin.place_cube(first, (x, y, top + s / 2))
    twin.place_cube(second, (x, y, top + 2.5 * s))  # a cube held over the tower, a cube's gap under it
    assert pilot.standing(third) == 1
    assert pilot.standing(first) == 0  # the cube to be carried is not counted
    assert pilot.standing() == 1


def _grasped(pilot, layout, twin, grasp) -> str:
    """The cube whose centre the grasp's TCP stands over (nearest horizontally)."""
    return min(pilot.order, key=lambda n: np.linalg.norm(np.asarray(twin.cube_pose(n)[0])[:2] - grasp.pose[0][:2]))


def test_a_dropped_cube_is_taken_again_where_it_lies_before_the_next(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    _stand(layout, twin, [first])  # the second was taken and dropped: it lies on the table
    x, y = layout.target.xy
    twin.place_cube(second, (x + 0.12, y + 0.05, layout.table.top_z + layout.cube_size / 2))
    release, grasp = _plan_cube(pilot, 2, retakes=0)
    assert _grasped(pilot, layout, twin, grasp) == second  # not the third: the paper's people re-picked
    assert release.level == 1 and pilot._retakes == 1


def test_a_round_ends_after_its_retakes_without_a_tower_mark(rig):
    layout, twin, pilot = rig
    first, second, third = pilot.order
    _stand(layout, twin, [first, second])  # the third was dropped, and no retake is left
    pilot._steps, pilot._step, pilot._level, pilot._retakes = [], None, 3, RETAKES_PER_TOWER
    pilot._plan_next()
    kinds = [(s.kind, s.mark) for s in pilot._steps]
    assert ("reset", "") in kinds and ("mark", "tower") not in kinds
    assert pilot._level == 0 and pilot._retakes == 0
    _stand(layout, twin, [first, second, third])  # a full tower: marked
    pilot._steps, pilot._level = [], 3
    pilot._plan_next()
    assert ("mark", "tower") in [(s.kind, s.mark) for s in pilot._steps]
