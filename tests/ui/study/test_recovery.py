"""After a crash the study's journal has an open session: the recovery dialog resumes it (paused,
every event kept) or closes it (events kept too). Unreadable journals and invalid protocols are
shown as problems, never raised."""

from __future__ import annotations

import pytest

from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import Step, StudySession
from telesim_gui.ui.study.study_mode import StudyMode
from telesim_gui.ui.study.study_panel import StudyPanel

from .conftest import activate, write_protocol


def crashed_session(folder, protocol_ref, clock, number=1):
    """A session whose app died mid-task: events logged, the journal never told."""
    journal = StudyJournal.open(folder)
    session = StudySession(journal, load_protocol(protocol_ref), Participant(f"P{number:02d}", number, consent=True),
                           clock=clock)
    session.skip()
    session.start()
    for kind in ("pick", "place", "pick"):
        clock.advance(5)
        session.log(kind)
    session_id = session.session_id
    journal.close()  # no close_session: this is what a crash leaves
    return session_id


@pytest.fixture
def fresh(qtbot, tmp_path, protocol_file, clock):
    """A new app start on the crashed study's folder: nothing opened yet."""
    session_id = crashed_session(tmp_path / "study", str(protocol_file), clock)
    mode = StudyMode(str(protocol_file), tmp_path / "study", clock=clock)
    panel = activate(qtbot, StudyPanel(mode))
    yield panel, mode, session_id
    panel.timer.stop()
    mode.shut_down()


def test_resume_brings_the_session_back_paused_with_its_events(qtbot, fresh):
    panel, mode, session_id = fresh
    dialog = panel.setup.offer_recovery()
    assert dialog.isVisible() and dialog.sessions.count() == 1
    assert "P01" in dialog.sessions.item(0).text() and "task" in dialog.sessions.item(0).text()
    dialog.resume_button.click()
    assert not dialog.isVisible()
    session = mode.session
    assert (session.session_id, session.step, session.phase) == (session_id, Step.PAUSED, "task")
    assert session.counts("manual")["pick"] == 2 and session.counts("manual")["place"] == 1
    assert [e.event for e in mode.journal.events(session_id)][:4] == ["phase_start", "pick", "place", "pick"]
    qtbot.waitUntil(lambda: panel.start_button.text() == "Resume")
    assert "interruption" in panel.phase_view.phase.text()
    assert panel.phase_view.countdown.text() == "01:45"  # 120 s task, 15 s run before the crash
    panel.start()
    panel.log("drop")
    assert mode.journal.events(session_id)[-1].event == "drop"


def test_close_it_closes_the_session_and_keeps_every_event(qtbot, fresh):
    panel, mode, session_id = fresh
    dialog = panel.setup.offer_recovery()
    dialog.close_button.click()
    assert not dialog.isVisible()
    assert mode.session is None
    record = mode.journal.session(session_id)
    assert record.state == "closed" and "interrupted" in record.close_reason
    assert [e.event for e in mode.journal.events(session_id)] == ["phase_start", "pick", "place", "pick", "phase_end"]
    assert panel.setup.offer_recovery() is None  # nothing left to offer


def test_an_unreadable_journal_is_a_problem_shown_not_raised(qtbot, tmp_path, protocol_file):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "journal.sqlite").write_bytes(b"this is not a database, it is a shopping list\n" * 20)
    panel = activate(qtbot, StudyPanel(StudyMode(str(protocol_file), folder)))
    assert panel.setup.offer_recovery() is None
    assert panel.setup.problems.isVisible() and "journal.sqlite" in panel.setup.problems.text()
    panel.setup.folder_edit.setText(str(folder))
    assert panel.setup.new_participant() is None
    assert "cannot be used" in panel.setup.problems.text()
    panel.timer.stop()


def test_an_invalid_protocol_lists_its_problems(qtbot, tmp_path):
    bad = write_protocol(tmp_path / "bad.yaml", task_s=-5, conditions=[
        {"name": "A", "robot": "no_such_robot", "controller": "x"}])
    panel = activate(qtbot, StudyPanel(StudyMode()))
    panel.setup.protocol_box.setCurrentText(str(bad))
    panel.setup.folder_edit.setText(str(tmp_path / "study"))
    assert panel.setup.open_study() is False
    lines = panel.setup.problems.text().splitlines()
    assert lines[0].startswith("The protocol cannot be used")
    assert any("task_s" in line for line in lines)
    assert panel.setup.mode.journal is None
    panel.timer.stop()


def test_closing_the_app_pauses_the_phase_where_it_was_for_the_next_start(qtbot, mode, clock):
    session = mode.begin(Participant("P05", 5, consent=True))
    session.start()
    clock.advance(7.25)  # between two checkpoints (every 2 s of phase time, on tick)
    mode.shut_down()
    assert mode.journal is None
    again = StudyMode(mode.protocol_ref, mode.chosen_folder, clock=clock)
    assert [r.session_id for r in again.interrupted_sessions()] == [session.session_id]
    resumed = again.resume(session.session_id)
    assert (resumed.step, resumed.elapsed_s) == (Step.PAUSED, 7.25)
    again.shut_down()
