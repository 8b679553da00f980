"""Paired comparison of conditions (within-subject): Wilcoxon signed-rank on each rate, towers
and SEQ, over the participants who have the metric in both conditions."""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

from telesim_gui.core.study.analysis.scores import METRICS, ParticipantScores
from telesim_gui.core.study.exports import fmt_number

TEST_COLUMNS = ("metric", "condition_a", "condition_b", "n", "statistic", "p_value", "test")
MIN_PAIRS = 2
DIFFERENCE_DECIMALS = 9


@dataclass(frozen=True)
class PairedTest:
    metric: str
    condition_a: str
    condition_b: str
    pairs: tuple[tuple[float, float], ...]  # (a, b) per participant, in participant order
    statistic: float | None
    p_value: float | None
    test: str  # the test run, or why none was

    @property
    def n(self) -> int:
        return len(self.pairs)

    def cells(self) -> list[str]:
        p = "" if self.p_value is None else repr(self.p_value)  # full precision: p can be 1e-9
        return [self.metric, self.condition_a, self.condition_b, str(self.n),
                fmt_number(self.statistic, 10), p, self.test]


def wilcoxon_pairs(pairs: Sequence[tuple[float, float]]) -> tuple[float | None, float | None, str]:
    """(statistic, p, description), or (None, None, why not) when the test is not defined."""
    if len(pairs) < MIN_PAIRS:
        return None, None, f"not run: {len(pairs)} paired participant(s), needs {MIN_PAIRS}"
    # Rates are fractions of small counts: 0.7 − 0.4 and 0.6 − 0.3 are one difference, but not in
    # floating point, and untied ranks would change the statistic and p. Rounded, they tie.
    differences = [round(a - b, DIFFERENCE_DECIMALS) for a, b in pairs]
    zeros = differences.count(0.0)
    if zeros == len(differences):
        return None, None, "not run: all differences are zero"
    from scipy.stats import wilcoxon

    # scipy warns when zeros or ties make it leave the exact distribution for the normal
    # approximation: its documented choice, and no news to print at every run.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        warnings.simplefilter("ignore", UserWarning)
        result = wilcoxon(differences, zero_method="wilcox", alternative="two-sided")
    test = "wilcoxon signed-rank, two-sided"
    if zeros:
        test += f", {zeros} zero difference(s) dropped"
    return float(result.statistic), float(result.pvalue), test


def paired_tests(scores: Sequence[ParticipantScores], conditions: Sequence[str],
                 metrics: Sequence[str] = METRICS) -> list[PairedTest]:
    by_key = {(s.participant_id, s.condition): s for s in scores}
    participants = sorted({s.participant_id for s in scores})
    rows = []
    for cond_a, cond_b in itertools.combinations(conditions, 2):
        for metric in metrics:
            pairs = []
            for p in participants:
                sa, sb = by_key.get((p, cond_a)), by_key.get((p, cond_b))
                va = sa.value(metric) if sa else None
                vb = sb.value(metric) if sb else None
                if va is not None and vb is not None:
                    pairs.append((va, vb))
            rows.append(PairedTest(metric, cond_a, cond_b, tuple(pairs), *wilcoxon_pairs(pairs)))
    return rows
