"""Towers per task phase by assistance mode (issue 17): does the twin's help build more?

One panel per robot (the conditions' robots, as sessions.csv names them), one box per mode in
the order direct, assisted_grasp, blend (modes the study does not have are left out), each
participant's count drawn over its box, and each box's mean written under it. A condition's
mode is the protocol's (sessions.csv's `assistance`); files from before it count as direct.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from telesim_gui.core.study.analysis.figures import (
    condition_color,
    new_figure,
    no_data,
    save_figure,
)
from telesim_gui.core.study.analysis.scores import ParticipantScores, mode_of
from telesim_gui.core.study.protocol import ASSIST_MODES

STEM = "towers_by_mode"


def towers_by_mode(scores: Sequence[ParticipantScores]) -> dict[str, dict[str, list[int]]]:
    """robot → mode → each participant × condition's towers in the task phase."""
    table: dict[str, dict[str, list[int]]] = {}
    for s in scores:
        table.setdefault(s.task.robot or "?", {}).setdefault(mode_of(s), []).append(s.task.towers)
    return table


def _modes(present) -> list[str]:
    known = [m for m in ASSIST_MODES if m in present]
    return known + sorted(m for m in present if m not in ASSIST_MODES)


def draw_towers_by_mode(scores: Sequence[ParticipantScores], out_dir: Path) -> list[Path]:
    table = towers_by_mode(scores)
    robots = sorted(table)
    fig = new_figure(max(4.0, 3.2 * len(robots)), 4.0)
    axes = fig.subplots(1, max(len(robots), 1), squeeze=False)[0]
    if not robots:
        no_data(axes[0], "no task phase")
    rng = np.random.default_rng(0)  # the jitter only: the same figure every run
    for ax, robot in zip(axes, robots, strict=False):
        modes = _modes(table[robot])
        data = [table[robot][m] for m in modes]
        box = ax.boxplot(data, positions=range(len(modes)), widths=0.6, patch_artist=True, manage_ticks=False,
                         medianprops={"color": "black"}, showfliers=False)
        for i, patch in enumerate(box["boxes"]):
            patch.set(facecolor=condition_color(ASSIST_MODES.index(modes[i]) if modes[i] in ASSIST_MODES else i),
                      alpha=0.5)
        for i, values in enumerate(data):
            ax.plot(i + rng.uniform(-0.15, 0.15, len(values)), values, "o", color="0.2", markersize=3)
        ax.set_xticks(range(len(modes)))
        ax.set_xticklabels([f"{m}\nmean {np.mean(v):.2g} (n={len(v)})" for m, v in zip(modes, data, strict=True)],
                           fontsize=8)
        ax.set_title(robot)
        ax.set_ylabel("towers per task phase")
        ax.set_ylim(bottom=0)
    fig.suptitle("Towers by assistance mode")
    return save_figure(fig, out_dir, STEM)
