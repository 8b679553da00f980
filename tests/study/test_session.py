"""A participant's session driven with a fake clock: the countdown (pauses excluded), phases
that end themselves at zero, the step that follows, logging, counters, towers and undo."""

from __future__ import annotations

from datetime import datetime

import pytest

from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol import Protocol
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import SessionStateError, Step, StudySession
from telesim_gui.testing.clock import FakeClock


def protocol(**changes) -> Protocol:
    raw = {"name": "pilot", "training_s": 60, "task_s": 120, "order": "latin_square", "conditions": [
        {"name": "A", "robot": "ur3_t42", "controller": "SenseGlove + Vive tracker"},
        {"name": "B", "robot": "baxter", "controller": "Valve Index controller"}]}
    return Protocol.model_validate(raw | changes)


@pytest.fixture
def journal(tmp_path):
    j = StudyJournal.open(tmp_path)
    yield j
    j.close()


@pytest.fixture
def clock():
    return FakeClock()


def session(journal, clock, number: int = 1, **options) -> StudySession:
    prot = options.pop("protocol", None) or protocol()
    return StudySession(journal, prot, Participant(f"P{number:02d}", number, consent=True), clock=clock, **options)


def kinds(journal, s: StudySession) -> list[tuple[str, str, float]]:
    return [(e.phase, e.event, e.t_s) for e in journal.events(s.session_id)]


def test_a_new_session_follows_the_participants_counterbalanced_order(journal, clock):
    first, second = session(journal, clock, 1), session(journal, clock, 2)
    assert [c.name for c in first.conditions] == ["A", "B"]
    assert [c.name for c in second.conditions] == ["B", "A"]
    assert (second.step, second.phase, second.condition.name, second.remaining_s) == (Step.READY, "training", "B", 60)
    assert journal.session(second.session_id).condition_order == ("B", "A")


def test_t_s_counts_from_the_phase_start_and_leaves_pauses_out(journal, clock):
    s = session(journal, clock)
    s.start()
    clock.advance(10.0)
    s.pause()
    clock.advance(100.0)  # paused: the participant rests, the countdown does not move
    assert s.remaining_s == 50.0
    s.resume()
    clock.advance(5.25)
    pick = s.log("pick", cube="left")
    assert pick.t_s == pytest.approx(15.25, abs=1e-9)
    assert s.remaining_s == pytest.approx(44.75)
    assert (pick.phase, pick.condition, pick.robot, pick.controller, pick.cube) == (
        "training", "A", "ur3_t42", "SenseGlove + Vive tracker", "left")
    assert datetime.fromisoformat(pick.wall_time).utcoffset() is not None  # ISO 8601 with its zone


def test_the_phase_ends_by_itself_at_zero_and_the_next_step_follows(journal, clock):
    s = session(journal, clock)
    ended = []
    s.phase_ended.connect(ended.append)
    s.start()
    clock.advance(59.9)
    s.tick()
    assert s.step == Step.RUNNING and ended == []
    clock.advance(0.2)
    s.tick()
    # Training over: phase_end at exactly its length, the task waits for the experimenter.
    assert (s.step, s.phase, s.remaining_s) == (Step.READY, "task", 120)
    assert [(r.phase, r.duration_s) for r in ended] == [("training", 60.0)]
    s.start()
    clock.advance(130.0)
    s.tick()
    assert s.step == Step.QUESTIONNAIRE
    assert kinds(journal, s) == [("training", "phase_start", 0.0), ("training", "phase_end", 60.0),
                                 ("task", "phase_start", 0.0), ("task", "phase_end", 120.0)]
    with pytest.raises(SessionStateError):
        s.log("pick")
    with pytest.raises(ValueError, match="seq"):
        s.submit_questionnaire({"seq": 9})
    s.submit_questionnaire({"seq": 4})
    assert (s.step, s.condition_index, s.condition.name, s.phase) == (Step.READY, 1, "B", "training")
    assert {r.seq for r in journal.phase_runs(s.session_id)} == {4}
    # The second condition, and the session is done and closed.
    for _ in range(2):
        s.start()
        clock.advance(200.0)
        s.tick()
    s.submit_questionnaire({"seq": "2"})
    assert s.step == Step.DONE and s.condition is None
    record = journal.session(s.session_id)
    assert (record.state, record.close_reason) == ("closed", "completed")
    assert [(r.condition, r.phase, r.seq) for r in journal.phase_runs(s.session_id)] == [
        ("A", "training", 4), ("A", "task", 4), ("B", "training", 2), ("B", "task", 2)]


def test_a_click_after_time_is_up_is_refused_and_ends_the_phase_at_its_length(journal, clock):
    s = session(journal, clock, auto_start_task=True)
    s.start()
    clock.advance(60.05)  # the GUI timer has not ticked yet
    with pytest.raises(SessionStateError, match="time was up"):
        s.log("pick")
    assert s.step == Step.RUNNING and s.phase == "task"  # auto-started, and the click is in neither
    assert [e.event for e in journal.events(s.session_id)] == ["phase_start", "phase_end", "phase_start"]
    assert journal.events(s.session_id)[1].t_s == 60.0


def test_auto_start_runs_the_task_right_after_training(journal, clock):
    s = session(journal, clock, auto_start_task=True)
    s.start()
    clock.advance(61.0)
    s.tick()
    assert (s.step, s.phase, s.elapsed_s) == (Step.RUNNING, "task", 0.0)
    clock.advance(3.0)
    assert s.log("pick").t_s == 3.0


def test_stop_ends_a_phase_early_and_skip_leaves_one_out(journal, clock):
    s = session(journal, clock)
    s.skip()  # a returning participant needs no training
    assert (s.step, s.phase) == (Step.READY, "task")
    s.start()
    clock.advance(42.0)
    s.stop()
    assert s.step == Step.QUESTIONNAIRE
    (run,) = journal.phase_runs(s.session_id)
    assert (run.phase, run.duration_s) == ("task", 42.0)
    end = journal.events(s.session_id)[-1]
    assert (end.event, end.t_s, end.note) == ("phase_end", 42.0, "stopped by the experimenter")


def test_a_protocol_without_training_starts_each_condition_with_its_task(journal, clock):
    s = session(journal, clock, protocol=protocol(training_s=0))
    assert s.phase == "task"


def test_consent_is_required(journal, clock):
    with pytest.raises(ValueError, match="consent"):
        StudySession(journal, protocol(), Participant("P09", 9), clock=clock)


def test_tower_index_counters_and_tower_time_per_source(journal, clock):
    s = session(journal, clock)
    s.skip()
    s.start()
    clock.advance(5.0)
    assert [s.log(k).tower_index for k in ("pick", "place", "pick", "drop", "pick", "place")] == [1] * 6
    clock.advance(20.0)
    assert s.log("tower").tower_index == 1
    assert s.log("reset").tower_index is None
    assert s.log("pick", source="auto").tower_index == 1  # the twin has seen no tower yet
    clock.advance(7.5)
    assert s.tower_elapsed_s() == 7.5 and s.tower_elapsed_s("auto") == 32.5
    assert s.log("pick").tower_index == 2
    assert s.counts() == {"pick": 4, "place": 2, "drop": 1, "collapse": 0, "tower": 1, "reset": 1, "note": 0}
    assert s.counts("auto")["pick"] == 1 and s.towers() == 1 and s.towers("auto") == 0


def test_undo_takes_back_the_experimenters_own_events_last_first_and_nothing_else(journal, clock):
    s = session(journal, clock)
    s.start()
    clock.advance(1.0)
    s.log("pick")
    clock.advance(60.0)
    s.tick()
    s.start()
    clock.advance(1.0)
    pick, place = s.log("pick"), s.log("place")
    auto_drop = s.log("drop", source="auto")
    tower = s.log("tower")
    undone = []
    s.event_undone.connect(undone.append)
    assert s.undo().event_id == tower.event_id  # type: ignore[union-attr]
    assert s.towers() == 0 and s.log("pick").tower_index == 1  # the tower count went back too
    assert [s.undo().event_id for _ in range(3)][1:] == [place.event_id, pick.event_id]  # type: ignore[union-attr]
    assert s.undo() is None  # the twin's drop, the phase_start and the training's pick remain
    assert [e.event_id for e in undone][:1] == [tower.event_id] and all(e.undone for e in undone)
    kept = [(e.phase, e.event, e.source) for e in journal.events(s.session_id)]
    assert kept == [("training", "phase_start", "manual"), ("training", "pick", "manual"),
                    ("training", "phase_end", "manual"), ("task", "phase_start", "manual"),
                    ("task", "drop", "auto")]
    assert s.counts("auto")["drop"] == 1 and auto_drop.event_id in {e.event_id for e in s.phase_events}
    assert len(journal.events(s.session_id, include_undone=True)) == 9  # nothing deleted


def test_the_panel_is_told_of_every_change(journal, clock):
    s = session(journal, clock)
    steps, logged = [], []
    s.changed.connect(lambda model: steps.append(model.step))
    s.event_logged.connect(logged.append)
    s.start()
    s.log("note", note="participant asked a question")
    s.pause()
    s.resume()
    assert steps == [Step.RUNNING, Step.RUNNING, Step.PAUSED, Step.RUNNING]
    assert [e.note for e in logged] == ["participant asked a question"]


def test_logging_needs_a_running_phase_and_a_known_kind(journal, clock):
    s = session(journal, clock)
    with pytest.raises(SessionStateError):
        s.log("pick")
    s.start()
    for bad in ("phase_end", "grab"):
        with pytest.raises(ValueError, match="cannot log"):
            s.log(bad)
    with pytest.raises(ValueError, match="source"):
        s.log("pick", source="camera")
    s.pause()
    assert s.log("reset").t_s == 0.0  # allowed while paused: resetting the cubes is what pauses are for


def test_the_after_condition_questionnaire_needs_every_item(journal, clock):
    prot = load_protocol().model_copy(update={"training_s": 0.0})
    prot = Protocol.model_validate(prot.model_dump() | {
        "questionnaires": {"after_condition": ["seq", "sus"]}})
    s = session(journal, clock, protocol=prot)
    s.start()
    clock.advance(700.0)
    s.tick()
    with pytest.raises(ValueError) as caught:
        s.submit_questionnaire({"seq": 3, "sus_1": 4})
    assert len(str(caught.value).splitlines()) == 9  # sus_2 … sus_10 missing
    answers = {"seq": 3} | {f"sus_{k}": 3 for k in range(1, 11)}
    s.submit_questionnaire(answers)
    stored = {(a.condition, a.item): a.value for a in journal.answers("P01")}
    assert stored[("Baxter", "seq")] == "3" and stored[("Baxter", "sus_10")] == "3"
    assert s.step == Step.READY and s.condition.name == "UR3"


def test_a_closed_session_keeps_why_it_closed_as_the_journal_has_it(journal, clock):
    s = session(journal, clock)
    assert s.close_reason is None
    s.start()
    s.close("the participant felt unwell")
    assert s.close_reason == "the participant felt unwell" == journal.session(s.session_id).close_reason
    journal.close()
    assert s.close_reason == "the participant felt unwell"  # readable with the journal closed
