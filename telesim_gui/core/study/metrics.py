"""Per participant × condition × phase metrics from the event log (docs/study-metrics.md).

The paper does not give its rate formulas, so ours are written once here, in METRIC_FORMULAS,
for the app to show next to every number it derives from them.

Which events count follows docs/study-metrics.md: with `source="manual"` a phase uses the
experimenter's events where the experimenter logged any task event, the twin's detections
otherwise; `"auto"` uses only detections and `"any"` both (a mixed count, for checking).
An experimenter's correction counts in the stream of the event it corrects (corrections.py).

The twin's help is timed from its own marks (assist_start / assist_end, source auto, whatever
source the task events are counted from): `assisted_s` is the time between each start and the
end after it, a start with no end running to the phase's end; `assistance` is the condition's
mode, from the protocol it was run with (`modes`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

from telesim_gui.core.study.records import TASK_EVENTS, PhaseRun, StudyEvent, effective_events

ASSIST_START, ASSIST_END = "assist_start", "assist_end"

SourceChoice = Literal["manual", "auto", "any"]
SOURCE_CHOICES: tuple[str, ...] = ("manual", "auto", "any")
RATES: tuple[str, ...] = ("placing_rate", "dropping_rate", "collapse_rate", "still_in_place_rate")

METRIC_FORMULAS: dict[str, str] = {
    "placing_rate": "places / picks",
    "dropping_rate": "drops / picks",
    "collapse_rate": "collapses / places",
    "still_in_place_rate": "max(places − collapses, 0) / picks",
    "towers": "number of tower events",
    "tower_k_s": "time of the k-th tower − time of the (k−1)-th tower (phase start for k = 1)",
    "assisted_share": "assisted_s / duration_s",
}
_LABELS = {"tower_k_s": "time of tower k"}
FORMULAS_TEXT = ("; ".join(f"{_LABELS.get(name, name.replace('_', ' '))} = {formula}"
                           for name, formula in METRIC_FORMULAS.items())
                 + ". A rate whose denominator is 0 is left empty and out of means. Undone events never count, nor do "
                 "events a correction replaced (the correction counts instead) or withdrew; the "
                 "study tables use the task phase only.")

PhaseKey = tuple[str, str, str, str]  # session_id, participant_id, condition, phase


def phase_key(row: StudyEvent | PhaseRun) -> PhaseKey:
    return (row.session_id, row.participant_id, row.condition, row.phase)


def ratio(numerator: int, denominator: int) -> float | None:
    """None, not 0, for an empty denominator: a participant who never picked has no placing rate."""
    return numerator / denominator if denominator else None


def tower_intervals(tower_times: Iterable[float]) -> tuple[float, ...]:
    """tower_k_s from the phase times of the tower events: each minus the one before, the first
    minus the phase start (t_s = 0)."""
    previous, intervals = 0.0, []
    for t in sorted(tower_times):
        intervals.append(t - previous)
        previous = t
    return tuple(intervals)


@dataclass(frozen=True)
class PhaseMetrics:
    """One row of sessions.csv. `source` says whose events were counted: "manual", "auto",
    "manual+auto" (source="any" with both), "none" (no task event at all) or "sessions.csv"
    (read back from an export with no events.csv rows for the phase)."""

    session_id: str
    participant_id: str
    condition: str
    robot: str
    controller: str
    phase: str
    picks: int = 0
    places: int = 0
    drops: int = 0
    collapses: int = 0
    towers: int = 0
    tower_times_s: tuple[float, ...] = ()
    duration_s: float | None = None
    seq: int | None = None
    source: str = "none"
    assistance: str = ""  # the condition's mode (direct, assisted_grasp, blend); "" if not known
    assisted_s: float | None = None  # the phase's time with the twin's help active; None if not known

    @property
    def key(self) -> PhaseKey:
        return (self.session_id, self.participant_id, self.condition, self.phase)

    @property
    def placing_rate(self) -> float | None:
        return ratio(self.places, self.picks)

    @property
    def dropping_rate(self) -> float | None:
        return ratio(self.drops, self.picks)

    @property
    def collapse_rate(self) -> float | None:
        return ratio(self.collapses, self.places)

    @property
    def still_in_place_rate(self) -> float | None:
        return ratio(max(self.places - self.collapses, 0), self.picks)

    @property
    def assisted_share(self) -> float | None:
        """The share of the phase's time with the twin's help active (None without a duration)."""
        if self.assisted_s is None or not self.duration_s:
            return None
        return min(self.assisted_s / self.duration_s, 1.0)

    def rate(self, name: str) -> float | None:
        if name not in RATES:
            raise KeyError(f"unknown rate {name!r} (known: {', '.join(RATES)})")
        return getattr(self, name)


def _effective(events: Iterable[StudyEvent]) -> list[StudyEvent]:
    # Undone events, and events a correction superseded or withdrew, never count; corrections do.
    return effective_events(events)


def _by_phase(events: Iterable[StudyEvent]) -> dict[PhaseKey, list[StudyEvent]]:
    groups: dict[PhaseKey, list[StudyEvent]] = {}
    for e in events:
        groups.setdefault(phase_key(e), []).append(e)
    return groups


def counted_source(events: Iterable[StudyEvent], source: SourceChoice = "manual") -> str:
    """Whose task events count for one phase's events under the interfaces.md rule."""
    if source not in SOURCE_CHOICES:
        raise ValueError(f"source must be one of {', '.join(SOURCE_CHOICES)}, not {source!r}")
    present = {e.source for e in events if e.event in TASK_EVENTS and not e.undone}
    if not present:
        return "none"
    if source == "any":
        return "+".join(s for s in ("manual", "auto") if s in present)
    if source == "auto":
        return "auto"
    return "manual" if "manual" in present else "auto"


def select_events(events: Iterable[StudyEvent], source: SourceChoice = "manual") -> list[StudyEvent]:
    """The effective events (undone, superseded and withdrawn ones dropped) with each phase's
    task events narrowed to the source the rule picks; resets, notes and phase marks are kept
    whoever logged them."""
    kept: list[StudyEvent] = []
    for group in _by_phase(_effective(events)).values():
        used = counted_source(group, source).split("+")
        kept.extend(e for e in group if e.event not in TASK_EVENTS or e.source in used)
    return kept


def assisted_seconds(events: Iterable[StudyEvent], phase_end_s: float | None) -> float:
    """The time between each assist_start and the assist_end after it, in one phase's events; a
    start never ended runs to `phase_end_s` (the phase's duration; or its last event if None).
    A second start before an end (not logged by the twin, but possible in a hand-edited file)
    does not restart the clock; an end with no start counts nothing."""
    ordered = sorted(events, key=lambda e: (e.t_s, e.event_id))
    total, since = 0.0, None
    for e in ordered:
        if e.event == ASSIST_START and since is None:
            since = e.t_s
        elif e.event == ASSIST_END and since is not None:
            total += max(e.t_s - since, 0.0)
            since = None
    if since is not None:
        end = phase_end_s if phase_end_s is not None else max(e.t_s for e in ordered)
        total += max(end - since, 0.0)
    return total


def _count(key: PhaseKey, events: list[StudyEvent], run: PhaseRun | None, source: SourceChoice,
           mode: str = "") -> PhaseMetrics:
    used = counted_source(events, source)
    task = [e for e in events if e.event in TASK_EVENTS and e.source in used.split("+")]
    n = {kind: sum(1 for e in task if e.event == kind) for kind in TASK_EVENTS}
    first = run or (events[0] if events else None)
    duration = run.duration_s if run else None
    if duration is None:  # no run recorded: the phase lasted until its end mark, if it has one
        ends = [e.t_s for e in events if e.event == "phase_end"]
        duration = max(ends) if ends else None
    return PhaseMetrics(
        *key[:3], robot=first.robot if first else "", controller=first.controller if first else "",
        phase=key[3], picks=n["pick"], places=n["place"], drops=n["drop"], collapses=n["collapse"],
        towers=n["tower"], tower_times_s=tower_intervals(e.t_s for e in task if e.event == "tower"),
        duration_s=duration, seq=run.seq if run else None, source=used, assistance=mode,
        assisted_s=assisted_seconds(events, duration))


def phase_metrics(events: Iterable[StudyEvent], runs: Iterable[PhaseRun] = (),
                  source: SourceChoice = "manual", modes: dict[tuple[str, str], str] | None = None) -> list[PhaseMetrics]:
    """One PhaseMetrics per participant × condition × phase: every run, in order, then every
    phase that has events but no run (a crash before the run was recorded still counts).
    `modes`: (session_id, condition) → the condition's assistance mode, where known."""
    groups = _by_phase(_effective(events))
    runs_by_key = {phase_key(r): r for r in runs}
    keys = list(runs_by_key) + [k for k in groups if k not in runs_by_key]
    modes = modes or {}
    return [_count(k, groups.get(k, []), runs_by_key.get(k), source, modes.get((k[0], k[2]), "")) for k in keys]


@dataclass(frozen=True)
class SourceComparison:
    """How many events of one kind the experimenter and the twin logged in one phase."""

    session_id: str
    participant_id: str
    condition: str
    phase: str
    event: str
    manual: int
    auto: int

    @property
    def agrees(self) -> bool:
        return self.manual == self.auto


def compare_sources(events: Iterable[StudyEvent], only_disagreements: bool = False) -> list[SourceComparison]:
    """Manual against automatic counts per phase and task event kind, for every phase with any
    task event; a phase only one side logged shows the other side as zeros."""
    rows: list[SourceComparison] = []
    for key, group in _by_phase(_effective(events)).items():
        task = [e for e in group if e.event in TASK_EVENTS]
        if not task:
            continue
        for kind in TASK_EVENTS:
            manual = sum(1 for e in task if e.event == kind and e.source == "manual")
            auto = sum(1 for e in task if e.event == kind and e.source == "auto")
            row = SourceComparison(*key, event=kind, manual=manual, auto=auto)
            if not (only_disagreements and row.agrees):
                rows.append(row)
    return rows
