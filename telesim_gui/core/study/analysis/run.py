"""One analysis run: study files in, tables (CSV) and figures (PNG, SVG) out, and the same
tables as Python data for the analysis window."""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from telesim_gui.core.study.analysis.paired_tests import TEST_COLUMNS, PairedTest, paired_tests
from telesim_gui.core.study.analysis.scores import (
    ParticipantScores,
    conditions_of,
    knows_modes,
    mode_of,
    participant_scores,
    study_metrics,
)
from telesim_gui.core.study.analysis.seq import SeqStats, draw_seq, seq_stats
from telesim_gui.core.study.analysis.summary import SUMMARY_COLUMNS, SummaryRow, summary_table
from telesim_gui.core.study.analysis.towers import (
    TOWER_COLUMNS,
    TowerRow,
    draw_completion,
    draw_tower_times,
    tower_table,
)
from telesim_gui.core.study.analysis.towers_by_mode import draw_towers_by_mode
from telesim_gui.core.study.exports import (
    StudyData,
    StudyFileError,
    fmt_number,
    read_study,
    write_csv,
)
from telesim_gui.core.study.metrics import RATES, SOURCE_CHOICES, SourceChoice

PARTICIPANT_COLUMNS = ("participant_id", "condition", "picks", "places", "drops", "collapses", "towers",
                       *RATES, "tower_times_s", "seq", "source", "assistance", "assisted_s", "assisted_share")


@dataclass
class AnalysisResult:
    """What one run found and wrote: the rows of every CSV as dataclasses, for a window to show
    without reading the files back. Rates are fractions (0.77), not percentages."""

    out_dir: Path
    source: str
    inputs: list[Path]
    conditions: list[str]
    participants: list[str]
    scores: list[ParticipantScores]
    summary: list[SummaryRow]
    towers: list[TowerRow]
    tests: list[PairedTest]
    seq: list[SeqStats]
    written: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # what the user should know about the data used
    elapsed_s: float = 0.0


def _participant_cells(s: ParticipantScores) -> list[str]:
    t = s.task
    return [s.participant_id, s.condition, str(t.picks), str(t.places), str(t.drops), str(t.collapses),
            str(t.towers), *(fmt_number(t.rate(r), 10) for r in RATES),
            ";".join(fmt_number(x) for x in t.tower_times_s), fmt_number(s.seq), t.source, mode_of(s),
            fmt_number(t.assisted_s), fmt_number(t.assisted_share, 10)]


def _notes(scores: Sequence[ParticipantScores], conditions: Sequence[str], source: str) -> list[str]:
    notes = []
    if source == "manual":
        fallback = [f"{s.participant_id}/{s.condition}" for s in scores if s.task.source == "auto"]
        if fallback:
            notes.append(f"{len(fallback)} task phase(s) had no manual events and were counted from the "
                         f"twin's detections: {', '.join(fallback)}")
    exported = [f"{s.participant_id}/{s.condition}" for s in scores if "sessions.csv" in s.task.source]
    if exported:
        notes.append(f"{len(exported)} task phase(s) have no rows in events.csv and were counted as "
                     f"sessions.csv has them (whatever source it was written with): {', '.join(exported)}")
    by_participant: dict[str, set[str]] = {}
    for s in scores:
        by_participant.setdefault(s.participant_id, set()).add(s.condition)
    missing = [f"{p} (no {', '.join(c for c in conditions if c not in have)})"
               for p, have in sorted(by_participant.items()) if len(have) < len(conditions)]
    if missing:
        notes.append(f"left out of the paired tests where a condition is missing: {', '.join(missing)}")
    return notes


def analyze_study(study: StudyData, out_dir: Path, source: SourceChoice = "manual",
                  figures: bool = True) -> AnalysisResult:
    """Every table and figure of the study into `out_dir`. StudyFileError if no task phase."""
    if source not in SOURCE_CHOICES:
        raise ValueError(f"source must be one of {', '.join(SOURCE_CHOICES)}, not {source!r}")
    started = time.perf_counter()
    scores = participant_scores(study, source)
    if not scores:
        raise StudyFileError([f"{', '.join(map(str, study.files)) or 'the study'}: no task phase to analyze"])
    conditions, metrics = conditions_of(scores), study_metrics(scores)
    result = AnalysisResult(
        Path(out_dir), source, list(study.files), conditions, sorted({s.participant_id for s in scores}),
        scores, summary_table(scores, conditions, metrics), tower_table(scores, conditions),
        paired_tests(scores, conditions, metrics), seq_stats(scores, conditions), notes=_notes(scores, conditions, source))
    out = result.out_dir
    result.written += [
        write_csv(out / "summary.csv", SUMMARY_COLUMNS, (r.cells() for r in result.summary)),
        write_csv(out / "towers.csv", TOWER_COLUMNS, (r.cells() for r in result.towers)),
        write_csv(out / "tests.csv", TEST_COLUMNS, (r.cells() for r in result.tests)),
        write_csv(out / "participants.csv", PARTICIPANT_COLUMNS, (_participant_cells(s) for s in scores)),
    ]
    if figures:
        result.written += draw_completion(result.towers, conditions, out)
        result.written += draw_tower_times(result.towers, conditions, out)
        result.written += draw_seq(result.seq, out)
        if knows_modes(scores):  # files from before the modes were exported: all direct, nothing to compare
            result.written += draw_towers_by_mode(scores, out)
    result.elapsed_s = time.perf_counter() - started
    return result


def run_analysis(paths: Iterable[Path | str], out_dir: Path | str, source: SourceChoice = "manual",
                 figures: bool = True) -> AnalysisResult:
    """`telesim-gui analyze` as a function: StudyFileError (a ValueError) for unreadable input."""
    started = time.perf_counter()
    result = analyze_study(read_study(paths), Path(out_dir), source, figures)
    result.elapsed_s = time.perf_counter() - started
    return result
