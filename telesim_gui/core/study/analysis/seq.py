"""The Single Ease Question, the paper's Fig. 6: one violin per condition, with mean and std."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from telesim_gui.core.study.analysis.figures import (
    condition_color,
    new_figure,
    no_data,
    save_figure,
)
from telesim_gui.core.study.analysis.scores import ParticipantScores
from telesim_gui.core.study.analysis.summary import describe

SEQ_SCALE = (1, 7)  # 1 = very difficult, 7 = very easy


@dataclass(frozen=True)
class SeqStats:
    condition: str
    values: tuple[int, ...]

    @property
    def n(self) -> int:
        return len(self.values)

    @property
    def mean(self) -> float | None:
        return describe(self.values)[1]

    @property
    def std(self) -> float | None:
        return describe(self.values)[2]


def seq_stats(scores: Sequence[ParticipantScores], conditions: Sequence[str]) -> list[SeqStats]:
    return [SeqStats(c, tuple(s.seq for s in scores if s.condition == c and s.seq is not None))
            for c in conditions]


def draw_seq(stats: Sequence[SeqStats], out_dir: Path) -> list[Path]:
    fig = new_figure(1.6 + 1.6 * max(len(stats), 1), 4.0)
    ax = fig.add_subplot()
    if not any(s.values for s in stats):
        no_data(ax, "no SEQ answers")
    for i, s in enumerate(stats):
        if not s.values:
            continue
        # A kernel density needs spread: a condition where everyone answered alike gets its points only.
        if len(set(s.values)) > 1:
            body = ax.violinplot([s.values], positions=[i], showextrema=False)["bodies"][0]
            body.set(facecolor=condition_color(i), edgecolor=condition_color(i), alpha=0.45)
        # Answers are whole numbers: spread equal ones sideways so each participant shows as a dot.
        jitter = [0.03 * (s.values[:j].count(v) - s.values.count(v) / 2) for j, v in enumerate(s.values)]
        ax.scatter([i + dx for dx in jitter], s.values, s=10, color=condition_color(i), alpha=0.5, zorder=2)
        if s.std is not None:
            ax.errorbar(i, s.mean, yerr=s.std, fmt="o", color="black", capsize=6, zorder=3)
        else:
            ax.plot(i, s.mean, "o", color="black", zorder=3)
        label = f"{s.mean:.2f} ± {s.std:.2f}" if s.std is not None else f"{s.mean:.2f}"
        ax.annotate(label, (i, SEQ_SCALE[1] + 0.35), ha="center", fontsize=9)
    if any(s.values for s in stats):
        ax.set_xticks(range(len(stats)), [s.condition for s in stats])
        ax.set_ylim(SEQ_SCALE[0] - 0.5, SEQ_SCALE[1] + 0.8)
        ax.set_yticks(range(SEQ_SCALE[0], SEQ_SCALE[1] + 1))
        ax.set_ylabel("SEQ (1 = very difficult, 7 = very easy)")
    ax.set_title("Single Ease Question")
    return save_figure(fig, out_dir, "seq")
