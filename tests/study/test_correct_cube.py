"""A correction's cube is one of the cubes of its phase's task: the task layout of the phase's
robot profile (ur3_t42: front, left, right). Another name is one sentence naming the cubes,
from the core and from `telesim-gui study correct`, and nothing is written."""

from __future__ import annotations

from telesim_gui.cli import main
from telesim_gui.core.study.corrections import correct_event, task_cubes
from telesim_gui.core.study.journal import StudyJournal, journal_path

from .test_corrections import build_study, count_rows


def test_the_task_cubes_are_the_profiles():
    assert task_cubes("ur3_t42") == ("front", "left", "right")
    assert task_cubes("no_such_robot") is None


def test_a_cube_not_in_the_task_is_refused_and_one_in_it_taken(tmp_path):
    folder = tmp_path / "study"
    _, ev = build_study(folder)
    rows = count_rows(journal_path(folder))
    with StudyJournal.open(folder) as journal:
        try:
            correct_event(journal, ev["t_pick1"].event_id, cube="back", reason="the video")
        except ValueError as exc:
            said = str(exc)
        else:
            raise AssertionError("a cube the task does not have was taken")
        assert said == ("there is no cube 'back' in the task of ur3_t42 (its cubes: front, left, right); "
                        "give one of them, or an empty cube for none")
        assert count_rows(journal_path(folder)) == rows, "nothing written"
        taken = correct_event(journal, ev["t_pick1"].event_id, cube="left", reason="the video")
        assert taken.cube == "left"
        emptied = correct_event(journal, ev["t_pick2"].event_id, cube="", reason="no cube in it")
        assert emptied.cube == ""


def test_the_command_says_it_in_one_line_and_exits_2(tmp_path, capsys):
    folder = tmp_path / "study"
    _, ev = build_study(folder)
    code = main(["study", "correct", str(folder), str(ev["t_pick1"].event_id), "--cube", "Front",
                 "--reason", "the video"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err
    assert "no cube 'Front' in the task of ur3_t42 (its cubes: front, left, right)" in err
