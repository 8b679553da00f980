"""Shared figure plumbing: one look for the paper's figures, saved as PNG and SVG.

Figures are built on matplotlib's object API (Figure, not pyplot): pyplot keeps a global
backend and figure registry, which a GUI thread pool must not share; Figure.savefig renders
with Agg for PNG and the SVG backend for SVG without touching that global state.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from telesim_gui.core.study.exports import atomic_writer

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FORMATS = ("png", "svg")
# Colour-blind-safe (Okabe–Ito), so two conditions stay distinguishable in print and on screen.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")


def condition_color(index: int) -> str:
    return PALETTE[index % len(PALETTE)]


def new_figure(width_in: float = 6.0, height_in: float = 4.0) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=100, layout="constrained")


def no_data(ax, message: str) -> None:
    """An empty study still gets its figure, saying why it is empty, so a script finds the file."""
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def save_figure(fig: Figure, out_dir: Path, stem: str, formats: Sequence[str] = FORMATS) -> list[Path]:
    """`stem`.png and `stem`.svg in `out_dir`, each written atomically. The SVG hash salt and the
    dropped dates keep files byte-identical between runs, so re-analysing shows no false diff."""
    import matplotlib

    written = []
    for fmt in formats:
        path = Path(out_dir) / f"{stem}.{fmt}"
        metadata = {"Date": None} if fmt == "svg" else {"Software": None}
        with matplotlib.rc_context({"svg.hashsalt": "telesim-gui"}), atomic_writer(path, binary=True) as fh:
            fig.savefig(fh, format=fmt, dpi=150, metadata=metadata)
        written.append(path)
    return written
