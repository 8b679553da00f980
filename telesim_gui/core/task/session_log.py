"""A simulated study session's journal side: the StudySession on the simulated clock, told the
time and the twin's events by a headless autopilot run.

Live (`telesim-gui autopilot`), the run's callbacks go straight to a SimulatedSession. In a
population (`--population N --jobs J`) each participant runs in a worker process that must not
write the study's journal: there a Timeline records the same calls, and the parent, which owns
the journal, replays them into a SimulatedSession — the session then reads the same clock at
every call as it would have live, so the journal holds what a single run would have written.
The twin's help starting and ending (`assist(event)`) is logged the same way: events of kinds
assist_start and assist_end, source auto, the goal as the cube and why it ended as the note.
"""

from __future__ import annotations

from dataclasses import dataclass, field

AUTO = "auto"
TICK = ""  # a Timeline entry that is a tick, not an event


def crosses_tenth(t: float) -> bool:
    """Whether the run's 10 ms clock reached a new tenth of a second at t: the session ticks then."""
    return int(t * 10) != int((t - 0.01) * 10)


class SimulatedSession:
    """The session, started, on a clock the run sets (`time(t)`); `event(kind, cube)` logs what
    the twin saw. An event after the phase's time ran out is not part of the task: counted in
    `late`, not logged. `recorder`: also put each logged event in the session's recording."""

    def __init__(self, journal, protocol, participant, recorder=None):
        from telesim_gui.core.study.session import StudySession

        self.now = 0.0
        self.late = 0
        self.recorder = recorder
        self.session = StudySession(journal, protocol, participant, clock=lambda: self.now)
        self.session.start()

    @property
    def session_id(self) -> str:
        return self.session.session_id

    def time(self, t: float) -> None:
        self.now = t
        if crosses_tenth(t):
            self.session.tick()

    def event(self, kind: str, cube: str = "", note: str = "") -> None:
        from telesim_gui.core.recording.taps import record_study_event
        from telesim_gui.core.study.session import SessionStateError

        try:
            logged = self.session.log(kind, cube=cube, note=note, source=AUTO)
        except SessionStateError:
            self.late += 1  # detected after the phase's time ran out: not part of the task
            return
        if self.recorder:
            record_study_event(self.recorder, self.now, logged)

    def assist(self, event) -> None:
        """The assistant's AssistEvent: its start or end, logged as the twin's own mark. One
        after the phase's time is not part of the task (counted in `late` as any event)."""
        self.event(event.kind, event.goal, event.note)

    def replay(self, timeline: Timeline) -> None:
        """What a worker's run said, in order, each at the clock it was said at."""
        for t, kind, cube, note in timeline.entries:
            self.now = t
            if kind == TICK:
                self.session.tick()
            else:
                self.event(kind, cube, note)

    def finish(self, stopped: bool, task_s: float) -> None:
        """The phase ends by itself at task_s (or where the run was stopped); the session closes."""
        if not stopped:
            self.now = task_s
        self.session.tick()
        self.session.close("autopilot run stopped" if stopped else "autopilot run complete")


@dataclass
class Timeline:
    """The calls a run made on its session, as (clock, kind, cube, note): kind TICK for a tick.
    Filled through the same time()/event()/assist() a SimulatedSession has, in a process without
    the journal."""

    entries: list[tuple[float, str, str, str]] = field(default_factory=list)
    now: float = 0.0

    def time(self, t: float) -> None:
        self.now = t
        if crosses_tenth(t):
            self.entries.append((t, TICK, "", ""))

    def event(self, kind: str, cube: str = "", note: str = "") -> None:
        self.entries.append((self.now, kind, cube, note))

    def assist(self, event) -> None:
        self.event(event.kind, event.goal, event.note)
