"""The twin's assistance marks in a session: logged by the twin only, kept in the journal with
their goal and reason, and never counted with the task's events nor numbered into a tower."""

from __future__ import annotations

import pytest

from telesim_gui.core.study.session import SessionStateError
from tests.study.test_session import clock, journal, session  # noqa: F401 - fixtures

__all__ = ["clock", "journal"]


def test_assist_marks_are_the_twins_kept_with_goal_and_reason_and_never_counted(journal, clock):  # noqa: F811
    s = session(journal, clock)
    s.start()
    s.log("pick", cube="cube_1", source="auto")
    clock.advance(2.0)
    start = s.log("assist_start", cube="cube_2", source="auto")
    clock.advance(1.5)
    end = s.log("assist_end", cube="cube_2", note="the lift is done", source="auto")
    s.log("tower", source="auto")
    assert (start.event, start.cube, start.t_s, start.tower_index) == ("assist_start", "cube_2", 2.0, None)
    assert (end.event, end.note, end.t_s, end.tower_index) == ("assist_end", "the lift is done", 3.5, None)
    counts = s.counts("auto")
    assert counts["pick"] == 1 and counts["tower"] == 1 and "assist_start" not in counts
    assert s.towers("auto") == 1
    stored = [(e.event, e.cube, e.note) for e in journal.events(s.session_id) if e.event.startswith("assist_")]
    assert stored == [("assist_start", "cube_2", ""), ("assist_end", "cube_2", "the lift is done")]


def test_the_experimenter_cannot_log_an_assist_mark_nor_outside_a_phase(journal, clock):  # noqa: F811
    s = session(journal, clock)
    with pytest.raises(SessionStateError):
        s.log("assist_start", cube="cube_1", source="auto")
    s.start()
    with pytest.raises(ValueError, match="the twin's own mark"):
        s.log("assist_start", cube="cube_1")
    with pytest.raises(ValueError, match="cannot log 'assist_middle'"):
        s.log("assist_middle", source="auto")
