"""A synthetic TELESIM study for tests, demos and the benchmark: plausible event logs whose
rates, tower counts and SEQ follow the paper's reported means (docs/study-metrics.md).

Each participant gets a skill per condition (a placing and a collapse probability drawn around
the paper's mean ± std, and a pace); the task phase is then played out pick by pick: a pick ends
in a place or a drop, a place may collapse the stack, three standing cubes make a tower and the
experimenter resets. The twin's detections copy the experimenter's log with jitter, misses and
false alarms, and a few phases lack a manual log, so every source rule has something to choose.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path

from telesim_gui.core.study.exports import export_study
from telesim_gui.core.study.records import Answer, PhaseRun, StudyEvent


@dataclass(frozen=True)
class ConditionModel:
    robot: str
    controller: str
    placing: tuple[float, float]  # mean, std of a participant's probability that a pick is placed
    collapse: tuple[float, float]  # mean, std of the probability that a place brings the stack down
    seq: tuple[float, float]
    pick_s: float  # median seconds from one pick to the next; tuned so towers match the paper


PAPER_CONDITIONS: dict[str, ConditionModel] = {
    "baxter_index": ConditionModel("baxter", "index", (0.7742, 0.1554), (0.1844, 0.1166), (3.32, 1.27), 50.0),
    "ur3_senseglove": ConditionModel("ur3_t42", "senseglove", (0.4629, 0.1797), (0.2225, 0.1246), (2.19, 1.14), 60.0),
}
CUBES = ("front", "right", "left")
STUDY_START = datetime(2024, 5, 6, 9, 0, tzinfo=timezone(timedelta(hours=2)))


@dataclass
class SyntheticStudy:
    events: list[StudyEvent] = field(default_factory=list)  # the journal, undone events included
    runs: list[PhaseRun] = field(default_factory=list)
    answers: list[Answer] = field(default_factory=list)


class _Log:
    """Appends events of one phase with consecutive IDs and wall times from the phase start."""

    def __init__(self, study: SyntheticStudy, run: PhaseRun, started: datetime):
        self.study, self.run, self.started = study, run, started

    def add(self, event: str, t_s: float, source: str = "manual", **extra) -> None:
        r, t_s = self.run, round(t_s, 3)
        wall = (self.started + timedelta(seconds=t_s)).isoformat(timespec="milliseconds")
        self.study.events.append(StudyEvent(len(self.study.events) + 1, r.session_id, r.participant_id,
                                            r.condition, r.robot, r.controller, r.phase, event,
                                            t_s, wall, source, **extra))


def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def _play_task(rng: random.Random, model: ConditionModel, duration_s: float) -> list[tuple[str, float, dict]]:
    """The experimenter's log of one task phase as (event, t_s, extra fields)."""
    p_place = _clip(rng.gauss(*model.placing), 0.05, 0.99)
    p_collapse = _clip(rng.gauss(*model.collapse), 0.0, 0.8)
    pace = model.pick_s * rng.lognormvariate(0.0, 0.35)
    log, t, stacked, towers = [], 0.0, 0, 0
    while True:
        t_pick = t + pace * 0.5 * rng.uniform(0.5, 1.5)
        t_release = t_pick + pace * 0.5 * rng.uniform(0.5, 1.5)
        if t_pick >= duration_s:
            break
        cube = CUBES[stacked]
        log.append(("pick", t_pick, {"cube": cube}))
        if t_release >= duration_s:  # still held at the end: neither placed nor dropped
            break
        t = t_release
        if rng.random() >= p_place:
            log.append(("drop", t, {"cube": cube}))
            continue
        log.append(("place", t, {"cube": cube}))
        stacked += 1
        if rng.random() < p_collapse:
            t += rng.uniform(0.5, 2.0)
            log.append(("collapse", t, {}))
            stacked = 0
        elif stacked == len(CUBES):
            towers += 1
            t += rng.uniform(1.0, 3.0)
            log.append(("tower", t, {"tower_index": towers}))
            t += rng.uniform(8.0, 15.0)  # the experimenter puts the cubes back on the triangle
            log.append(("reset", t, {}))
            stacked = 0
    return [e for e in log if e[1] < duration_s]


def _log_detections(rng: random.Random, log: _Log, manual: list[tuple[str, float, dict]]) -> None:
    """The twin's view: late by a detector's latency, now and then a miss or a false drop."""
    for event, t, extra in manual:
        if event == "reset" or rng.random() < 0.04:
            continue
        log.add(event, t + rng.uniform(0.05, 0.4), "auto", **extra)
        if event == "place" and rng.random() < 0.03:
            log.add("drop", t + rng.uniform(0.5, 1.0), "auto", cube=extra.get("cube", ""))


def synthesize_study(participants: int = 40, conditions: dict[str, ConditionModel] | None = None,
                     seed: int = 0, training_s: float = 300.0, task_s: float = 600.0,
                     without_manual_share: float = 0.05) -> SyntheticStudy:
    """The journal of a whole within-subject study, condition order alternating by participant."""
    rng, study = random.Random(seed), SyntheticStudy()
    models = conditions or PAPER_CONDITIONS
    for n in range(1, participants + 1):
        pid, sid = f"P{n:02d}", f"S{n:02d}"
        study.answers += [Answer(pid, "", "age", str(rng.randint(19, 58))),
                          Answer(pid, "", "gender", rng.choice(("female", "male", "male", "non-binary"))),
                          Answer(pid, "", "vr_experience", str(rng.randint(1, 5))),
                          Answer(pid, "", "robot_experience", str(rng.randint(2, 5)))]
        order = list(models) if n % 2 else list(models)[::-1]
        clock = STUDY_START + timedelta(days=(n - 1) // 6, hours=(n - 1) % 6 + 1)
        for condition in order:
            model = models[condition]
            seq = round(_clip(rng.gauss(*model.seq), 1, 7))
            for phase, duration in (("training", training_s), ("task", task_s)):
                run = PhaseRun(sid, pid, condition, model.robot, model.controller, phase, duration, seq)
                study.runs.append(run)
                log = _Log(study, run, clock)
                log.add("phase_start", 0.0)
                if phase == "task":
                    manual = _play_task(rng, model, duration)
                    if rng.random() >= without_manual_share:
                        for event, t, extra in manual:
                            if rng.random() < 0.02:  # a mis-tap, undone at once: kept in the journal only
                                log.add(rng.choice(("pick", "drop")), t, undone=True)
                            log.add(event, t, **extra)
                    _log_detections(rng, log, manual)
                log.add("phase_end", duration)
                clock += timedelta(seconds=duration + 60)
            study.answers.append(Answer(pid, condition, "seq", str(seq)))
    return study


def write_synthetic_study(out_dir: Path, participants: int = 40, seed: int = 0, **kwargs) -> list[Path]:
    """events.csv, sessions.csv and questionnaire.csv of a synthetic study in `out_dir`."""
    study = synthesize_study(participants, seed=seed, **kwargs)
    return export_study(Path(out_dir), study.events, study.runs, study.answers)

