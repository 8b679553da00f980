"""After a crash: every event whose log() had returned is in the journal (a SIGKILLed process
proves it), and an interrupted session comes back where it was, paused, with all its events."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol import Protocol
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import Step, StudySession
from telesim_gui.testing.clock import FakeClock

REPO = Path(__file__).resolve().parents[2]

# A study PC logging as fast as it can: each id is printed only once log() has returned.
LOGGER = r"""
import sys
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import StudySession

if __name__ == "__main__":
    journal = StudyJournal.open(sys.argv[1])
    session = StudySession(journal, load_protocol(), Participant("P01", 1, consent=True))
    session.skip()
    session.start()
    print("session", session.session_id, flush=True)
    kinds = ("pick", "place", "pick", "drop")
    n = 0
    while True:
        event = session.log(kinds[n % 4])
        print(event.event_id, flush=True)
        n += 1
"""


def test_every_event_logged_before_a_sigkill_is_in_the_journal(tmp_path):
    env = os.environ | {"PYTHONPATH": str(REPO)}
    child = subprocess.Popen([sys.executable, "-c", LOGGER, str(tmp_path)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, cwd=REPO, env=env)
    printed: list[int] = []
    try:
        header = child.stdout.readline()  # type: ignore[union-attr]
        assert header.startswith("session "), child.stderr.read()  # type: ignore[union-attr]
        session_id = header.split()[1]
        deadline = time.monotonic() + 15
        while len(printed) < 40 and time.monotonic() < deadline:
            printed.append(int(child.stdout.readline()))  # type: ignore[union-attr]
    finally:
        child.send_signal(signal.SIGKILL)  # mid-stream: no atexit, no close, no final commit
        rest, _ = child.communicate(timeout=10)
    assert child.returncode == -signal.SIGKILL
    printed += [int(line) for line in rest.splitlines() if line.strip().isdigit()]
    assert len(printed) >= 40

    with StudyJournal.open(tmp_path) as journal:
        stored = {e.event_id for e in journal.events(session_id)}
        assert set(printed) <= stored
        assert [s.session_id for s in journal.open_sessions()] == [session_id]
        # And the session picks up with all of them counted.
        recovered = StudySession.recover(journal, session_id)
        assert recovered.step == Step.PAUSED and recovered.phase == "task"
        assert sum(recovered.counts().values()) >= len(printed)  # the restart note is one more


@pytest.fixture
def clock():
    return FakeClock()


def crashed_mid_task(tmp_path, clock) -> tuple[str, list[int]]:
    """A session whose app died 42.5 s into the first condition's task, after logging a tower."""
    prot = Protocol.model_validate(load_protocol().model_dump() | {"training_s": 60.0, "task_s": 120.0})
    journal = StudyJournal.open(tmp_path)
    s = StudySession(journal, prot, Participant("P02", 2, consent=True), clock=clock)
    s.start()
    clock.advance(61.0)
    s.tick()
    s.start()
    ids = []
    for kind, dt in (("pick", 10.0), ("place", 5.0), ("pick", 5.0), ("place", 5.0), ("pick", 5.0),
                     ("place", 5.0), ("tower", 1.0)):
        clock.advance(dt)
        s.tick()
        ids.append(s.log(kind).event_id)
    ids.append(s.log("pick", source="auto").event_id)
    clock.advance(6.5)
    s.tick()  # checkpoints the clock at 42.5 s
    journal.close()  # what is left of a killed process: the file
    return s.session_id, ids


def test_an_interrupted_phase_comes_back_paused_where_it_was_with_every_event(tmp_path, clock):
    session_id, ids = crashed_mid_task(tmp_path, clock)
    clock.advance(300.0)  # the restart takes five minutes: they count as a pause
    journal = StudyJournal.open(tmp_path)
    (open_session,) = journal.open_sessions()
    s = StudySession.recover(journal, open_session.session_id, clock=clock)
    assert [c.name for c in s.conditions] == ["UR3", "Baxter"]  # participant 2's order, from the journal
    assert (s.step, s.condition.name, s.phase, s.interrupted) == (Step.PAUSED, "UR3", "task", True)
    assert s.elapsed_s == pytest.approx(42.5) and s.remaining_s == pytest.approx(77.5)
    assert s.counts()["place"] == 3 and s.towers() == 1 and s.counts("auto")["pick"] == 1
    assert set(ids) <= {e.event_id for e in journal.events(session_id)}
    note = journal.events(session_id)[-1]
    assert note.event == "note" and note.t_s == pytest.approx(42.5) and "interrupted" in note.note
    (task_run,) = [r for r in journal.phase_run_records(session_id) if r.run.phase == "task"]
    assert task_run.interruptions == 1

    # Undo still takes back the experimenter's last event (the tower), not the app's note.
    assert s.undo().event == "tower"  # type: ignore[union-attr]
    s.resume()
    clock.advance(7.5)
    assert s.log("tower").t_s == pytest.approx(50.0) and s.log("pick").tower_index == 2
    clock.advance(80.0)
    s.tick()
    assert s.step == Step.QUESTIONNAIRE
    assert [r.duration_s for r in journal.phase_runs(session_id)] == [60.0, 120.0]


def test_a_phase_whose_time_was_up_ends_at_once_on_recovery(tmp_path, clock):
    session_id, _ = crashed_mid_task(tmp_path, clock)
    journal = StudyJournal.open(tmp_path)
    journal.checkpoint_phase(journal.running_phase(session_id).run_id, 120.0, paused=False)  # type: ignore[union-attr]
    s = StudySession.recover(journal, session_id, clock=clock)
    assert s.step == Step.QUESTIONNAIRE
    end = journal.events(session_id)[-1]
    assert (end.event, end.t_s, end.note) == ("phase_end", 120.0, "interrupted")


def test_a_session_between_phases_comes_back_at_the_same_step(tmp_path, clock):
    journal = StudyJournal.open(tmp_path)
    s = StudySession(journal, load_protocol(), Participant("P03", 3, consent=True), clock=clock)
    s.skip()
    s.start()
    clock.advance(601.0)
    s.tick()
    journal.close()
    journal = StudyJournal.open(tmp_path)
    again = StudySession.recover(journal, s.session_id, clock=clock)
    assert (again.step, again.condition_index, again.interrupted) == (Step.QUESTIONNAIRE, 0, False)
    again.submit_questionnaire({"seq": 5})
    assert (again.step, again.condition.name, again.phase) == (Step.READY, "UR3", "training")
    journal.close()
    journal = StudyJournal.open(tmp_path)
    third = StudySession.recover(journal, s.session_id, clock=clock)
    assert (third.step, third.condition.name, third.phase) == (Step.READY, "UR3", "training")


def test_a_closed_session_is_not_resumed(tmp_path, clock):
    journal = StudyJournal.open(tmp_path)
    s = StudySession(journal, load_protocol(), Participant("P04", 4, consent=True), clock=clock)
    s.start()
    s.close("participant withdrew")
    assert journal.events(s.session_id)[-1].note == "participant withdrew"
    with pytest.raises(ValueError, match="withdrew"):
        StudySession.recover(journal, s.session_id, clock=clock)
