"""End session part-way through a condition: asked first (No keeps the session going), and once
ended the panel says it ended early and where, never "All conditions done" (which stays the
words for a session whose last questionnaire was answered)."""

from __future__ import annotations

from PySide6.QtCore import Qt

from telesim_gui.core.study.session import Step
from telesim_gui.ui.study.setup_box import END_CONFIRM

from ..dialogs import answer, question
from .conftest import begin


def test_ending_part_way_asks_first_and_then_says_it_ended_early(qtbot, panel, mode, clock):
    session = begin(mode)
    panel.start()  # condition 1/2 (A), training
    clock.advance(5)
    panel.log("pick")
    qtbot.mouseClick(panel.setup.end_button, Qt.MouseButton.LeftButton)
    text = answer(qtbot, panel.setup, yes=False, name=END_CONFIRM)
    assert "P01's session" in text and "condition 1/2 (A), training phase, running" in text
    assert "cannot be resumed" in text
    assert session.step == Step.RUNNING and mode.journal.session(session.session_id).state == "open"

    qtbot.mouseClick(panel.setup.end_button, Qt.MouseButton.LeftButton)
    answer(qtbot, panel.setup, yes=True, name=END_CONFIRM)
    assert session.step == Step.DONE
    assert mode.journal.session(session.session_id).close_reason == "ended by the experimenter"
    assert "ended early, in condition 1/2 (A), training phase, running" in panel.messages[-1]
    qtbot.waitUntil(lambda: "ended early" in panel.phase_view.condition.text(), timeout=5000)  # the queued repaint
    shown = panel.phase_view.condition.text()
    assert "Session ended early" in shown and "All conditions done" not in shown
    assert "session ended early" in panel.phase_view.phase.text()
    assert "session complete" not in panel.phase_view.phase.text()
    assert not panel.setup.end_button.isEnabled()


def test_a_question_left_open_does_nothing_once_the_session_is_over(qtbot, panel, mode):
    session = begin(mode)
    box = panel.setup.end_session()
    assert box is not None and question(panel.setup, END_CONFIRM) is box
    panel.setup.end_session_now()  # ended meanwhile (a restart, another path)
    before = list(panel.messages)
    answer(qtbot, panel.setup, yes=True, name=END_CONFIRM)
    assert session.step == Step.DONE and panel.messages == before  # not ended twice, nothing new said


def test_a_completed_session_says_all_conditions_done(qtbot, panel, mode, clock):
    session = begin(mode)
    for _ in session.conditions:
        session.skip()  # training
        panel.start()
        clock.advance(121)
        panel.tick()
        panel.questionnaire_dialog.form.fields["seq"].buttons[5].click()
        panel.questionnaire_dialog.submit_button.click()
    assert session.step == Step.DONE
    panel.refresh()
    assert panel.phase_view.condition.text() == "All conditions done."
    assert "session complete" in panel.phase_view.phase.text()
    assert panel.setup.end_session() is None  # nothing to end: no question
