"""How far a cube may hang past the one below it and still be placed (detector.py, OVERHANG):
measured along the faces of the cube below, in the table plane, against that cube as it stands."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.detector import OVERHANG
from telesim_gui.core.twin.transforms import quat_about_z
from tests.task.test_detector import Story


@pytest.fixture(scope="module")
def task():
    return load_profile("ur3_t42", deep=False).profile.task


@pytest.fixture
def story(task):
    return Story(task)


def _second_on(story: Story, below_at, offset) -> list[tuple[str, str]]:
    """The first cube stacked (then set `below_at`, if given), the second let go `offset` from
    the first as it stands: the second's events."""
    first, second = story.names()[:2]
    story.stack(first, 0)
    if below_at is not None:
        story.set(first, **below_at)
        story.wait(0.1)
    story.pick(second)
    rest = story.pos(first) + [offset[0], offset[1], story.size]
    return story.kinds(story.let_go(second, rest))


def test_off_along_both_faces_by_less_than_the_overhang_is_a_place(story):
    # 0.25 of a side past each face: 0.35 of a side from the centre, which a distance would refuse.
    d = 0.25 * story.size
    assert np.hypot(d, d) > OVERHANG * story.size
    assert _second_on(story, None, (d, d)) == [("place", story.names()[1])]


def test_past_the_overhang_along_one_face_is_a_drop(story):
    assert _second_on(story, None, (0.0, 0.35 * story.size)) == [("drop", story.names()[1])]


def test_the_faces_are_the_cube_below_s_turned_as_it_is(story):
    # The cube below turned 45° about the vertical: 0.25 of a side along the world's x and y is
    # 0.35 of a side along one of its faces.
    turned = {"orientation": tuple(quat_about_z(np.radians(45.0)))}
    d = 0.25 * story.size
    assert _second_on(story, turned, (d, d)) == [("drop", story.names()[1])]


def test_measured_against_the_cube_below_where_it_stands_now(story):
    # Nudged 10 mm after it was placed (no collapse: under half a side), the cube below is where
    # the next one is judged against; 0.2 of a side off it now is 0.4 off where it first rested.
    x, y, z = story.on_target(0)
    nudged = {"position": (x + 0.01, y, z)}
    assert _second_on(story, nudged, (0.2 * story.size, 0.0)) == [("place", story.names()[1])]
    assert ("collapse", "") not in story.kinds()
