"""The countdown on a fake clock: mm:ss shown, pauses left out, the phase ends by itself at zero,
and the protocol's next step follows (task → questionnaire → next condition)."""

from __future__ import annotations

from telesim_gui.core.study.session import Step
from telesim_gui.ui.study.phase_view import countdown_text, elapsed_text

from .conftest import begin, logged


def test_countdown_reads_up_and_the_stopwatch_down():
    assert countdown_text(600) == "10:00"
    assert countdown_text(59.01) == "01:00"  # a second still to go shows it
    assert countdown_text(0.4) == "00:01"
    assert countdown_text(0) == countdown_text(-3) == "00:00"
    assert elapsed_text(83.9) == "01:23"


def test_the_countdown_follows_the_session_clock_and_pauses(qtbot, panel, mode, clock):
    begin(mode)
    assert panel.phase_view.countdown.text() == "01:00"  # training_s: 60, before Start
    panel.start()
    clock.advance(12.5)
    panel.tick()
    assert panel.phase_view.countdown.text() == "00:48"
    assert panel.phase_view.tower.text() == "Tower 1: 00:12"
    panel.pause()
    clock.advance(100)
    panel.tick()
    assert panel.phase_view.countdown.text() == "00:48"
    assert "PAUSED" in panel.phase_view.phase.text()


def test_phases_end_at_zero_and_the_questionnaire_follows_the_task(qtbot, panel, mode, clock):
    session = begin(mode)
    panel.start()
    clock.advance(60.05)
    panel.tick()  # the 10 Hz timer's job: the training ends by itself
    assert (session.phase, session.step) == ("task", Step.READY)
    assert panel.phase_view.countdown.text() == "02:00"
    panel.start()
    panel.log("pick")
    clock.advance(50)
    panel.log("tower")
    qtbot.waitUntil(lambda: panel.phase_view.tower.text() == "Tower 2: 00:00")
    clock.advance(70.05)
    panel.tick()
    assert session.step == Step.QUESTIONNAIRE
    qtbot.waitUntil(lambda: panel.questionnaire_dialog is not None and panel.questionnaire_dialog.isVisible())
    ends = [e for e in mode.journal.events(session.session_id) if e.event == "phase_end"]
    assert [(e.phase, e.t_s) for e in ends] == [("training", 60.0), ("task", 120.0)]
    assert panel.phase_view.countdown.text() == "--:--"
    # Answering moves the session on to the participant's second condition.
    dialog = panel.questionnaire_dialog
    dialog.form.fields["seq"].buttons[5].click()
    dialog.submit_button.click()
    assert not dialog.isVisible()
    assert (session.condition.name, session.phase, session.step) == ("B", "training", Step.READY)
    assert [(a.condition, a.item, a.value) for a in mode.journal.answers("P01") if a.condition] == [("A", "seq", "5")]
    qtbot.waitUntil(lambda: "Condition 2/2" in panel.phase_view.condition.text())


def test_stop_ends_a_phase_early_and_a_closed_dialog_comes_back_with_next(qtbot, panel, mode, clock):
    session = begin(mode)
    panel.next()  # skip the training
    panel.start()
    clock.advance(30)
    panel.stop_button.click()
    assert session.step == Step.QUESTIONNAIRE
    qtbot.waitUntil(lambda: panel.questionnaire_dialog is not None)
    panel.questionnaire_dialog.reject()  # "Later"
    assert panel.next_button.text() == "Questionnaire…"
    panel.next_button.click()
    assert panel.questionnaire_dialog.isVisible()
    assert logged(mode)[-1] == ("phase_end", "manual")
    assert mode.journal.phase_runs(session.session_id)[-1].duration_s == 30.0
