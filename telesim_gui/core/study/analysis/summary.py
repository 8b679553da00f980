"""The paper's Table I: each metric's spread across participants, per condition."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from telesim_gui.core.study.analysis.scores import METRICS, ParticipantScores
from telesim_gui.core.study.exports import fmt_number

SUMMARY_COLUMNS = ("condition", "metric", "n", "min", "mean", "std", "max")


@dataclass(frozen=True)
class SummaryRow:
    """`n` counts the participants the metric is defined for (an empty denominator is left
    out, not taken as 0); `std` is the sample standard deviation (ddof = 1), None below n = 2."""

    condition: str
    metric: str
    n: int
    min: float | None
    mean: float | None
    std: float | None
    max: float | None

    def cells(self) -> list[str]:
        return [self.condition, self.metric, str(self.n),
                *(fmt_number(x, 10) for x in (self.min, self.mean, self.std, self.max))]


def describe(values: Sequence[float]) -> tuple[float | None, float | None, float | None, float | None]:
    """(min, mean, sample std, max); None for what an empty sample (or a single value's std) lacks."""
    n = len(values)
    if n == 0:
        return None, None, None, None
    mean = math.fsum(values) / n
    std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else None
    return min(values), mean, std, max(values)


def summary_table(scores: Sequence[ParticipantScores], conditions: Sequence[str],
                  metrics: Sequence[str] = METRICS) -> list[SummaryRow]:
    rows = []
    for condition in conditions:
        of_condition = [s for s in scores if s.condition == condition]
        for metric in metrics:
            values = [v for v in (s.value(metric) for s in of_condition) if v is not None]
            rows.append(SummaryRow(condition, metric, len(values), *describe(values)))
    return rows
