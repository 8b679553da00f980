"""Each participant's task-phase result per condition: the unit every study-level table counts.

The counts come from events.csv under the source rule; a phase events.csv has no rows for falls
back to the counts sessions.csv was written with. A participant run twice in one condition
(a restarted session) has the counts of both runs added, so rates stay places / picks overall.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from telesim_gui.core.study.exports import StudyData
from telesim_gui.core.study.metrics import (
    RATES,
    PhaseMetrics,
    SourceChoice,
    phase_key,
    phase_metrics,
)

METRICS: tuple[str, ...] = (*RATES, "towers", "seq")
# The twin's help, for studies whose files say the conditions' modes (study_metrics): conditions
# that differ only in their mode are summarised and paired on it too (0 under direct control).
ASSIST_METRIC = "assisted_share"
SEQ_ITEMS = ("seq", "single_ease_question")  # questionnaire.csv item names that hold the SEQ


@dataclass(frozen=True)
class ParticipantScores:
    participant_id: str
    condition: str
    task: PhaseMetrics  # the task phase's counts (summed over runs, if more than one)
    seq: int | None = None

    def value(self, metric: str) -> float | None:
        """The metric as a number, None where it is undefined (an empty denominator, no SEQ)."""
        if metric in RATES:
            return self.task.rate(metric)
        if metric == "towers":
            return float(self.task.towers)
        if metric == "seq":
            return None if self.seq is None else float(self.seq)
        if metric == ASSIST_METRIC:
            return self.task.assisted_share
        raise KeyError(f"unknown metric {metric!r} (known: {', '.join(METRICS)})")


def phase_results(study: StudyData, source: SourceChoice = "manual") -> list[PhaseMetrics]:
    """Every phase of the study, counted from events where there are any."""
    with_events = {phase_key(e) for e in study.events}
    exported = {m.key: m for m in study.sessions}
    counted = phase_metrics(study.events, study.runs, source)
    result = [m if m.key in with_events or m.key not in exported else exported[m.key] for m in counted]
    seen = {m.key for m in result}
    result += [m for m in study.sessions if m.key not in seen]
    # Rows that came from events only carry no SEQ, nor the condition's assistance mode (the
    # protocol's, not an event's); sessions.csv may still have them.
    return [m if m.key not in exported else
            replace(m, seq=m.seq if m.seq is not None else exported[m.key].seq,
                    assistance=m.assistance or exported[m.key].assistance)
            for m in result]


def _add(a: PhaseMetrics, b: PhaseMetrics) -> PhaseMetrics:
    durations = [d for d in (a.duration_s, b.duration_s) if d is not None]
    assisted = [x for x in (a.assisted_s, b.assisted_s) if x is not None]
    return replace(a, picks=a.picks + b.picks, places=a.places + b.places, drops=a.drops + b.drops,
                   collapses=a.collapses + b.collapses, towers=a.towers + b.towers,
                   tower_times_s=a.tower_times_s + b.tower_times_s,
                   duration_s=sum(durations) if durations else None, seq=a.seq if a.seq is not None else b.seq,
                   source=a.source if a.source == b.source else f"{a.source}, {b.source}",
                   assistance=a.assistance or b.assistance, assisted_s=sum(assisted) if assisted else None)


def participant_scores(study: StudyData, source: SourceChoice = "manual") -> list[ParticipantScores]:
    """One score per participant × condition that has a task phase, sorted by condition then ID.
    The SEQ is the task row's, else the training row's, else questionnaire.csv's `seq` item."""
    phases = phase_results(study, source)
    task: dict[tuple[str, str], PhaseMetrics] = {}
    for m in phases:
        if m.phase == "task":
            key = (m.participant_id, m.condition)
            task[key] = _add(task[key], m) if key in task else m
    seq: dict[tuple[str, str], int] = {}
    for m in sorted(phases, key=lambda m: m.phase != "task"):  # task rows first: they win
        if m.seq is not None:
            seq.setdefault((m.participant_id, m.condition), m.seq)
    for a in study.answers:
        if a.item.strip().lower() in SEQ_ITEMS and a.value.strip().isdigit():
            seq.setdefault((a.participant_id, a.condition), int(a.value))
    return [ParticipantScores(p, c, task[(p, c)], seq.get((p, c)))
            for p, c in sorted(task, key=lambda k: (k[1], k[0]))]


def conditions_of(scores: list[ParticipantScores]) -> list[str]:
    return sorted({s.condition for s in scores})


def knows_modes(scores: list[ParticipantScores]) -> bool:
    """Whether the files say the conditions' assistance modes (written since issue 17)."""
    return any(s.task.assistance for s in scores)


def study_metrics(scores: list[ParticipantScores]) -> tuple[str, ...]:
    """The metrics the study's tables have: METRICS, and assisted_share where the modes are known."""
    return (*METRICS, ASSIST_METRIC) if knows_modes(scores) else METRICS


def mode_of(score: ParticipantScores) -> str:
    """The condition's assistance mode; `direct` where the files do not say (they predate it)."""
    return score.task.assistance or "direct"
