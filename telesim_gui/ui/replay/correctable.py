"""Which of a recording's study events the experimenter may correct from the replay.

Not a phase's boundaries (the app's frame of the trial), nor the twin's assistance marks
(`assist_start`, `assist_end`): when the twin helped is the app's own log of what it did, not an
observation an experimenter revises, and "correcting" one into a pick would add a task event
that never was (core/study/corrections.py keeps them out of what a correction may say, too).
"""

from __future__ import annotations

from telesim_gui.core.study.records import StudyEvent

PHASE_BOUNDARIES = ("phase_start", "phase_end")


def why_not_correctable(event: StudyEvent | None) -> str | None:
    """One line for people on why `event` is not corrected here, or None if it may be."""
    if event is None:
        return "no study event at or before the playhead to correct"
    if event.event in PHASE_BOUNDARIES:
        return f"event {event.event_id} is a {event.event}: it marks the phase's run and is not corrected"
    if event.event.startswith("assist_"):
        return (f"event {event.event_id} is the twin's {event.event}: when the twin helped is the app's "
                "own log, not an observation to correct")
    return None
