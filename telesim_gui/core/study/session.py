"""One participant's run through a protocol: the model a study panel observes (no Qt).

For each condition in the participant's order: training → task → questionnaire, then the next
condition, until done. Each phase is a countdown (PhaseClock) that ends by itself at zero when
tick() sees it; the experimenter starts each phase, may pause, resume or stop it, and logs what
the participant does. Everything goes to the journal as it happens; the model only mirrors the
current phase (counters, towers) so the panel need not query the file at 10 Hz.

`phase` is the phase that is ready or running; while the questionnaire is due it stays "task".
The counters show the last phase run until the next one starts.

Not thread-safe: call it from one thread (the GUI's). The twin's event detector runs elsewhere
and hands its events to that thread (a queued signal) before calling log(..., source="auto").

A session interrupted by a crash is rebuilt with StudySession.recover (session_recovery.py says
what comes back and how).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from enum import StrEnum

from telesim_gui.core.events import Emitter
from telesim_gui.core.study.countdown import PhaseClock
from telesim_gui.core.study.journal import StudyDiskFault, StudyJournal
from telesim_gui.core.study.journal_rows import now_iso
from telesim_gui.core.study.protocol import Condition, Protocol
from telesim_gui.core.study.questionnaires import Questionnaire, parse_answers
from telesim_gui.core.study.records import Answer, Participant, PhaseRun, StudyEvent
from telesim_gui.core.study.session_recovery import Resumption, read_resumption

LOGGABLE = ("pick", "place", "drop", "collapse", "tower", "reset", "note")
# The twin's help starting and ending (core/task/assist/): logged by the twin only, never counted
# with the task's events nor numbered into a tower; the exports time the assisted share from them.
ASSIST_MARKS = ("assist_start", "assist_end")
NUMBERED = ("pick", "place", "drop", "collapse", "tower")  # carry the tower they belong to
SOURCES = ("manual", "auto")


class Step(StrEnum):
    READY = "ready"  # `phase` of the current condition waits for start()
    RUNNING = "running"
    PAUSED = "paused"
    QUESTIONNAIRE = "questionnaire"  # the condition's task is over; its answers are due
    DONE = "done"


class SessionStateError(RuntimeError):
    """An action the session's current step does not allow (e.g. logging with no phase running)."""


class StudySession:
    def __init__(self, journal: StudyJournal, protocol: Protocol, participant: Participant, *,
                 clock: Callable[[], float] = time.monotonic, wall_clock: Callable[[], str] = now_iso,
                 auto_start_task: bool = False, checkpoint_s: float = 2.0, session_id: str | None = None):
        """Start a new session for `participant` (registered in the journal if new; consent is
        required), or with `session_id` attach to one already in the journal (see recover)."""
        self.journal, self.protocol = journal, protocol
        self._clock, self._wall_clock = clock, wall_clock
        self.auto_start_task = auto_start_task
        self.checkpoint_s = checkpoint_s
        self.participant = self._registered(participant)
        if session_id is None:
            self.conditions = protocol.order_for(self.participant.number)
            self.session_id = journal.start_session(self.participant.participant_id, protocol.name,
                                                    protocol.model_dump_json(), [c.name for c in self.conditions],
                                                    wall_time=wall_clock())
        else:
            self.session_id = session_id
            self.conditions = [protocol.condition(n) for n in journal.session(session_id).condition_order]
        self.condition_index = 0
        self.phase = self._first_phase()
        self.step = Step.READY
        self.interrupted = False  # the current phase was picked up after a crash
        self.close_reason: str | None = None  # once closed: why, as the journal has it ("completed", …)
        self._countdown: PhaseClock | None = None
        self._run_id: int | None = None
        self._checkpointed_s = 0.0
        self._events: list[StudyEvent] = []  # the current phase's effective events, both sources
        self.changed: Emitter[StudySession] = Emitter()  # step, phase, condition, counters
        self.event_logged: Emitter[StudyEvent] = Emitter()
        self.event_undone: Emitter[StudyEvent] = Emitter()
        self.phase_ended: Emitter[PhaseRun] = Emitter()

    @classmethod
    def recover(cls, journal: StudyJournal, session_id: str, **options) -> StudySession:
        """Rebuild an interrupted session (journal.open_sessions()) where it stopped."""
        found = read_resumption(journal, session_id)
        session = cls(journal, found.protocol, found.participant, session_id=session_id, **options)
        session.resume_where_stopped(found)
        return session

    def resume_where_stopped(self, found: Resumption) -> None:
        """Take up where the journal says this session stood: between phases at its cursor; in
        the phase that was running, paused at the time it had run (a note says so), or, if that
        phase's time was already up, with the phase ended "interrupted"."""
        self.condition_index, self.phase = found.condition_index, found.phase
        if found.run_id is None:
            step = Step(found.step)
            self.step = Step.READY if step in (Step.RUNNING, Step.PAUSED) else step
            if self.step == Step.DONE:  # completed but not closed: close it now
                self.journal.close_session(self.session_id, "completed")
                self.close_reason = "completed"
            return
        elapsed, length = found.elapsed_s, self.phase_length_s
        self._run_id, self._events = found.run_id, list(found.events)
        self._countdown = PhaseClock(self._clock, length, elapsed)  # paused
        self._checkpointed_s, self.interrupted = elapsed, True
        with self._atomically():
            self.journal.mark_interrupted(found.run_id)
            if elapsed >= length:
                self.step = Step.PAUSED
            else:
                note = f"interrupted: the app stopped during this phase; picked up paused at t_s={elapsed:.3f}"
                self._events.append(self._write_event("note", elapsed, note=note, by_app=True))
                self._checkpoint()
                self._set_step(Step.PAUSED)
        if elapsed >= length:
            self._end_phase(length, "interrupted")

    def _registered(self, participant: Participant) -> Participant:
        known = self.journal.participant(participant.participant_id)
        if known is None:
            known = self.journal.add_participant(participant)
        elif known.number != participant.number:
            raise ValueError(f"participant '{known.participant_id}' is number {known.number} in the journal, "
                             f"not {participant.number}")
        if not known.consent:
            if not participant.consent:
                raise ValueError(f"participant '{known.participant_id}' has not given consent")
            self.journal.set_consent(known.participant_id, True)
            known = self.journal.participant(known.participant_id)
        return known  # type: ignore[return-value]

    def _first_phase(self) -> str:
        return "training" if self.protocol.training_s > 0 else "task"

    # --- what the panel shows -----------------------------------------------------------------

    @property
    def condition(self) -> Condition | None:
        return self.conditions[self.condition_index] if self.step != Step.DONE else None

    @property
    def phase_running(self) -> bool:
        return self.step in (Step.RUNNING, Step.PAUSED)

    @property
    def phase_length_s(self) -> float:
        return self.protocol.phase_length_s(self.phase)

    @property
    def elapsed_s(self) -> float:
        """Time the current phase has run, pauses excluded (what t_s counts)."""
        return min(self._countdown.elapsed_s, self.phase_length_s) if self._countdown else 0.0

    @property
    def remaining_s(self) -> float:
        if self._countdown is None:
            return self.phase_length_s if self.step == Step.READY else 0.0
        return self._countdown.remaining_s

    @property
    def questionnaires(self) -> list[Questionnaire]:
        return self.protocol.questionnaires.after_condition

    @property
    def phase_events(self) -> tuple[StudyEvent, ...]:
        return tuple(self._events)

    def counts(self, source: str = "manual") -> dict[str, int]:
        """This phase's events per kind, from one source (the experimenter's or the twin's)."""
        found = dict.fromkeys(LOGGABLE, 0)
        for event in self._events:
            if event.source == source and event.event in found:
                found[event.event] += 1
        return found

    def towers(self, source: str = "manual") -> int:
        return sum(1 for e in self._events if e.source == source and e.event == "tower")

    def tower_elapsed_s(self, source: str = "manual") -> float:
        """How long the tower in progress has taken: since the last tower, or the phase start."""
        last = max((e.t_s for e in self._events if e.source == source and e.event == "tower"), default=0.0)
        return max(self.elapsed_s - last, 0.0)

    # --- the experimenter's controls ----------------------------------------------------------

    def start(self) -> None:
        """Start the phase that is ready."""
        self._require(Step.READY, "start a phase")
        condition = self.conditions[self.condition_index]
        with self._atomically():
            self._run_id = self.journal.start_phase(self.session_id, self.condition_index, condition.name,
                                                    condition.robot, condition.controller, self.phase,
                                                    wall_time=self._wall_clock())
            self._write_event("phase_start", 0.0)
            self._set_step(Step.RUNNING)
        self._events, self._checkpointed_s, self.interrupted = [], 0.0, False
        self._countdown = PhaseClock(self._clock, self.phase_length_s)
        self._countdown.resume()
        self.changed.emit(self)

    def pause(self) -> None:
        self._require(Step.RUNNING, "pause")
        assert self._countdown is not None
        with self._atomically():
            self._countdown.pause()
            self._checkpoint()
            self._set_step(Step.PAUSED)
        self.changed.emit(self)

    def resume(self) -> None:
        """Go on after a pause (also after a crash: a recovered phase waits paused)."""
        self._require(Step.PAUSED, "resume")
        assert self._countdown is not None
        with self._atomically():
            self._countdown.resume()
            self._checkpoint()
            self._set_step(Step.RUNNING)
        self.changed.emit(self)

    def stop(self, note: str = "stopped by the experimenter") -> None:
        """End the running phase now, before its time is up."""
        if not self.phase_running:
            raise SessionStateError(f"cannot stop: no phase is running (step {self.step})")
        self._end_phase(self.elapsed_s, note)

    def skip(self) -> None:
        """Leave out the phase that is ready (nothing is recorded for it)."""
        self._require(Step.READY, "skip a phase")
        with self._atomically():
            self._after_phase()
        self.changed.emit(self)
        self._maybe_auto_start()

    def tick(self) -> None:
        """Call ~10 times a second: ends the phase when its time is up, checkpoints its clock."""
        if self.step != Step.RUNNING or self._countdown is None:
            return
        if self._countdown.expired:
            self._end_phase(self.phase_length_s, "")
        elif self._countdown.elapsed_s - self._checkpointed_s >= self.checkpoint_s:
            with self._atomically():
                self._checkpoint()

    def log(self, kind: str, cube: str = "", note: str = "", source: str = "manual") -> StudyEvent:
        """Record a pick, place, drop, collapse, tower, reset or note in the running phase (or,
        source auto, the twin's assist_start / assist_end: `cube` the goal, `note` why it ended)."""
        if kind not in LOGGABLE + ASSIST_MARKS:
            raise ValueError(f"cannot log '{kind}' (use one of {', '.join(LOGGABLE)})")
        if source not in SOURCES:
            raise ValueError(f"source must be manual or auto (got {source!r})")
        if kind in ASSIST_MARKS and source != "auto":
            raise ValueError(f"'{kind}' is the twin's own mark (source auto), not the experimenter's")
        if self.step == Step.RUNNING and self._countdown is not None and self._countdown.expired:
            self.tick()  # a click after time is up belongs to no phase (and must not go to the next)
            raise SessionStateError(f"the phase's time was up: '{kind}' was not logged")
        if not self.phase_running:
            raise SessionStateError(f"no phase is running: '{kind}' was not logged")
        tower_index = self.towers(source) + 1 if kind in NUMBERED else None
        event = self._write_event(kind, self.elapsed_s, source=source, cube=cube, note=note, tower_index=tower_index)
        self._events.append(event)
        self.event_logged.emit(event)
        self.changed.emit(self)
        return event

    def undo(self) -> StudyEvent | None:
        """Take back the experimenter's last manual event of this phase (never the twin's, never a
        phase boundary). Returns it, marked undone, or None if there is nothing to take back."""
        if not self.phase_running:
            return None
        event = self.journal.undo_last(self.session_id, wall_time=self._wall_clock())
        if event is None:
            return None
        self._events = [e for e in self._events if e.event_id != event.event_id]
        self.event_undone.emit(event)
        self.changed.emit(self)
        return event

    def submit_questionnaire(self, answers: Mapping[str, object]) -> dict[str, str]:
        """Record the after-condition answers ({item id: value}; SEQ at least) and move on to the
        next condition. ValueError, one line per item, if any answer is missing or invalid."""
        self._require(Step.QUESTIONNAIRE, "record the questionnaire")
        parsed = parse_answers(self.questionnaires, answers)
        condition, pid, when = self.conditions[self.condition_index], self.participant.participant_id, self._wall_clock()
        with self._atomically():
            for item, value in parsed.items():
                if item == "seq":
                    self.journal.set_seq(self.session_id, condition.name, int(value), wall_time=when)
                else:
                    self.journal.record_answer(Answer(pid, condition.name, item, value),
                                               session_id=self.session_id, wall_time=when)
            self._after_questionnaire()
        self.changed.emit(self)
        return parsed

    def close(self, reason: str = "ended by the experimenter") -> None:
        """End the session for good, wherever it is; a running phase ends with `reason`."""
        if self.step == Step.DONE:
            return
        with self._atomically():
            if self.phase_running:
                self._write_phase_end(self.elapsed_s, reason)
            self.journal.close_session(self.session_id, reason, wall_time=self._wall_clock())
        self.step, self._countdown, self.close_reason = Step.DONE, None, reason
        self.changed.emit(self)

    # --- transitions --------------------------------------------------------------------------

    @contextmanager
    def _atomically(self) -> Iterator[None]:
        """One journal transaction, and the session's own state with it: if the disk refuses the
        commit (StudyDiskFault), the session is put back as it was, so what it shows is what the
        journal holds, and the same action can be taken again once the disk is back."""
        saved = (self.step, self.phase, self.condition_index, self.interrupted, copy.copy(self._countdown),
                 self._run_id, self._checkpointed_s, list(self._events), self.close_reason)
        try:
            with self.journal.transaction():
                yield
        except StudyDiskFault:
            (self.step, self.phase, self.condition_index, self.interrupted, self._countdown,
             self._run_id, self._checkpointed_s, self._events, self.close_reason) = saved
            raise

    def _require(self, step: Step, action: str) -> None:
        if self.step != step:
            raise SessionStateError(f"cannot {action} now (step {self.step}, needs {step})")

    def _set_step(self, step: Step) -> None:
        self.step = step
        self.journal.set_cursor(self.session_id, self.condition_index, self.phase, step.value)

    def _checkpoint(self) -> None:
        assert self._countdown is not None and self._run_id is not None
        self._checkpointed_s = self._countdown.elapsed_s
        self.journal.checkpoint_phase(self._run_id, self._checkpointed_s, self._countdown.paused)

    def _write_event(self, kind: str, t_s: float, *, source: str = "manual", cube: str = "", note: str = "",
                     tower_index: int | None = None, by_app: bool = False) -> StudyEvent:
        condition = self.conditions[self.condition_index]
        return self.journal.log(
            session_id=self.session_id, participant_id=self.participant.participant_id, condition=condition.name,
            robot=condition.robot, controller=condition.controller, phase=self.phase, event=kind, t_s=t_s,
            wall_time=self._wall_clock(), source=source, cube=cube, tower_index=tower_index, note=note,
            by_app=by_app)

    def _write_phase_end(self, t_s: float, note: str) -> PhaseRun:
        assert self._run_id is not None
        when = self._wall_clock()
        self._write_event("phase_end", t_s, note=note)
        self.journal.end_phase(self._run_id, t_s, wall_time=when)
        return next(r.run for r in self.journal.phase_run_records(self.session_id) if r.run_id == self._run_id)

    def _end_phase(self, t_s: float, note: str) -> None:
        with self._atomically():
            run = self._write_phase_end(t_s, note)
            self._after_phase()
        self._countdown, self._run_id = None, None
        self.phase_ended.emit(run)
        self.changed.emit(self)
        self._maybe_auto_start()

    def _after_phase(self) -> None:
        """Training leads to the task; the task to the questionnaire."""
        if self.phase == "training":
            self.phase = "task"
            self._set_step(Step.READY)
        else:
            self._set_step(Step.QUESTIONNAIRE)

    def _after_questionnaire(self) -> None:
        if self.condition_index + 1 < len(self.conditions):
            self.condition_index += 1
            self.phase = self._first_phase()
            self._set_step(Step.READY)
        else:
            self.journal.close_session(self.session_id, "completed", wall_time=self._wall_clock())
            self.step, self.close_reason = Step.DONE, "completed"

    def _maybe_auto_start(self) -> None:
        if self.auto_start_task and self.step == Step.READY and self.phase == "task":
            self.start()
