"""Picking up a session the app was running when it stopped (a crash, a power cut, a kill).

What an experimenter expects after a restart is to carry on with the same participant, not to
lose the phase or re-run it: the participant's time budget per phase is part of the protocol,
and the towers built so far count. So:

- the session comes back at the condition and step it had reached, with the protocol and the
  condition order it started with (stored in the journal, not re-read from the protocol file);
- a phase that was running comes back PAUSED at the time it had run (its last checkpoint, or its
  last event if later), with every event logged so far; the experimenter presses resume when
  the participant is ready. The time the app was down counts as a pause. The phase run counts
  one more interruption and a note event (written by the app, so undo() leaves it alone) says
  where it was picked up, for whoever reads events.csv;
- a phase whose time was already up ends at once (phase_end noting "interrupted") and the
  session moves on as if it had ended normally.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from telesim_gui.core.study.countdown import PhaseClock
from telesim_gui.core.study.protocol import Protocol

if TYPE_CHECKING:
    from telesim_gui.core.study.journal import StudyJournal
    from telesim_gui.core.study.session import StudySession

PHASE_BOUNDARIES = ("phase_start", "phase_end")


def recover(cls: type[StudySession], journal: StudyJournal, session_id: str, **options) -> StudySession:
    from telesim_gui.core.study.session import Step

    record = journal.session(session_id)
    if record.state != "open":
        raise ValueError(f"session '{session_id}' was closed ({record.close_reason}): nothing to resume")
    protocol = Protocol.model_validate_json(record.protocol_json)
    participant = journal.participant(record.participant_id)
    if participant is None:
        raise ValueError(f"session '{session_id}': its participant '{record.participant_id}' is missing")
    session = cls(journal, protocol, participant, session_id=session_id, **options)

    run = journal.running_phase(session_id)
    if run is None:
        # Transitions commit with the cursor, so a cursor without a running phase is between phases.
        session.condition_index = min(record.cursor_condition, len(session.conditions) - 1)
        session.phase = record.cursor_phase
        step = Step(record.cursor_step)
        session.step = Step.READY if step in (Step.RUNNING, Step.PAUSED) else step
        if session.step == Step.DONE:  # completed but not closed: close it now
            journal.close_session(session_id, "completed")
        return session

    events = journal.events(session_id, run_id=run.run_id)
    elapsed = max([run.run.duration_s, *(e.t_s for e in events)])
    session.condition_index, session.phase = run.condition_index, run.run.phase
    session._run_id = run.run_id
    session._events = [e for e in events if e.event not in PHASE_BOUNDARIES]
    session._countdown = PhaseClock(session._clock, session.phase_length_s, elapsed)  # paused
    session._checkpointed_s = elapsed
    session.interrupted = True
    length = session.phase_length_s
    with journal.transaction():
        journal.mark_interrupted(run.run_id)
        if elapsed >= length:
            session.step = Step.PAUSED
        else:
            note = f"interrupted: the app stopped during this phase; picked up paused at t_s={elapsed:.3f}"
            session._events.append(session._write_event("note", elapsed, note=note, by_app=True))
            session._checkpoint()
            session._set_step(Step.PAUSED)
    if elapsed >= length:
        session._end_phase(length, "interrupted")
    return session
