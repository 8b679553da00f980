"""Towers, the paper's Fig. 4 and 5: how many participants reached the k-th tower, and how long
each tower took those who did."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from telesim_gui.core.study.analysis.figures import (
    condition_color,
    new_figure,
    no_data,
    save_figure,
)
from telesim_gui.core.study.analysis.scores import ParticipantScores
from telesim_gui.core.study.exports import fmt_number

TOWER_COLUMNS = ("condition", "tower_index", "n_participants", "pct_participants", "time_min_s",
                 "time_q1_s", "time_median_s", "time_q3_s", "time_max_s")


@dataclass(frozen=True)
class TowerRow:
    """The k-th tower in one condition. `times_s` are tower_k_s of the participants who built it
    (kept for the box plot; the CSV has their five-number summary, quartiles interpolated)."""

    condition: str
    tower_index: int
    n_participants: int
    pct_participants: float
    times_s: tuple[float, ...]

    @property
    def five_numbers(self) -> tuple[float | None, ...]:
        if not self.times_s:
            return (None,) * 5
        return tuple(float(q) for q in np.percentile(self.times_s, [0, 25, 50, 75, 100]))

    def cells(self) -> list[str]:
        return [self.condition, str(self.tower_index), str(self.n_participants),
                fmt_number(self.pct_participants, 10), *(fmt_number(x) for x in self.five_numbers)]


def tower_table(scores: Sequence[ParticipantScores], conditions: Sequence[str]) -> list[TowerRow]:
    """k runs to the most towers anyone built in any condition, so conditions line up row by row
    (a condition where nobody reached k shows 0 %)."""
    most = max((s.task.towers for s in scores), default=0)
    rows = []
    for condition in conditions:
        of_condition = [s for s in scores if s.condition == condition]
        for k in range(1, most + 1):
            reached = [s for s in of_condition if s.task.towers >= k]
            # A sessions.csv row edited by hand may list fewer times than towers: no time, no guess.
            times = tuple(s.task.tower_times_s[k - 1] for s in reached if len(s.task.tower_times_s) >= k)
            pct = 100.0 * len(reached) / len(of_condition) if of_condition else 0.0
            rows.append(TowerRow(condition, k, len(reached), pct, times))
    return rows


def _indices(rows: Sequence[TowerRow]) -> list[int]:
    return sorted({r.tower_index for r in rows})


def draw_completion(rows: Sequence[TowerRow], conditions: Sequence[str], out_dir: Path) -> list[Path]:
    """Fig. 4: grouped bars, % of participants with at least k towers."""
    fig = new_figure()
    ax = fig.add_subplot()
    ks = _indices(rows)
    if not ks:
        no_data(ax, "no tower was built")
    width = 0.8 / max(len(conditions), 1)
    for i, condition in enumerate(conditions):
        pct = {r.tower_index: r.pct_participants for r in rows if r.condition == condition}
        xs = [k + (i - (len(conditions) - 1) / 2) * width for k in ks]
        ax.bar(xs, [pct.get(k, 0.0) for k in ks], width, label=condition, color=condition_color(i))
    if ks:
        ax.set_xticks(ks)
        ax.set_xlabel("tower k")
        ax.set_ylabel("participants with at least k towers (%)")
        ax.set_ylim(0, 100)
        ax.legend(frameon=False)
    ax.set_title("Towers completed")
    return save_figure(fig, out_dir, "towers_completion")


def draw_tower_times(rows: Sequence[TowerRow], conditions: Sequence[str], out_dir: Path) -> list[Path]:
    """Fig. 5: box plots of tower_k_s, one box per condition at each k (empty where nobody got there)."""
    fig = new_figure()
    ax = fig.add_subplot()
    ks = [k for k in _indices(rows) if any(r.times_s for r in rows if r.tower_index == k)]
    if not ks:
        no_data(ax, "no tower was built")
    width = 0.8 / max(len(conditions), 1)
    for i, condition in enumerate(conditions):
        by_k = {r.tower_index: r.times_s for r in rows if r.condition == condition and r.times_s}
        at = [k for k in ks if k in by_k]
        if not at:
            continue
        box = ax.boxplot([by_k[k] for k in at], positions=[k + (i - (len(conditions) - 1) / 2) * width for k in at],
                         widths=width * 0.9, patch_artist=True, manage_ticks=False,
                         medianprops={"color": "black"})
        for patch in box["boxes"]:
            patch.set(facecolor=condition_color(i), alpha=0.6)
        ax.plot([], [], "s", color=condition_color(i), label=condition)  # one legend entry per condition
    if ks:
        ax.set_xticks(ks)
        ax.set_xlabel("tower k")
        ax.set_ylabel("time for tower k (s)")
        ax.legend(frameon=False)
    ax.set_title("Time per tower")
    return save_figure(fig, out_dir, "towers_time")
