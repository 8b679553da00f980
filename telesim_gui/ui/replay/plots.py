"""The replay's plots: joints, gripper and cycle time over a window around the playhead.

What a recording holds, not what the live plots show: latency is not recorded (the pose's send
time is the tracker's clock), so the replay plots the commanded joints, the gripper as commanded
and as reported, and the pipeline's cycle time. Units are picked so the numbers read as they are
(joints in degrees, the TCP error in mm, the cycle in ms), and no axis rescales itself: pyqtgraph
would write "(x0.001)" beside flat or small data. A cursor line marks now; the data are re-cut
only when the playhead leaves the middle of the drawn window (a seek, or playing on), so
playing costs a line move per frame, not a redraw.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QHBoxLayout, QWidget

from telesim_gui.core.recording.timeline import ReplayTimeline

WINDOW_S = 20.0  # seconds shown, the playhead in the middle
RECUT_S = WINDOW_S / 4  # how far the playhead may wander from the middle before the data are re-cut
MAX_POINTS = 600
JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def _plot(title: str, unit: str) -> pg.PlotWidget:
    plot = pg.PlotWidget()
    plot.setTitle(title)
    plot.setLabel("left", unit)
    plot.setLabel("bottom", "s")
    for side in ("left", "bottom"):
        plot.getAxis(side).enableAutoSIPrefix(False)  # the unit is in the label: no "(x0.001)"
    plot.showGrid(x=True, y=True, alpha=0.2)
    plot.setMouseEnabled(x=False, y=True)
    plot.hideButtons()
    return plot


class ReplayPlots(QWidget):
    def __init__(self, timeline: ReplayTimeline, fk: Callable[[np.ndarray], np.ndarray] | None = None,
                 parent=None) -> None:
        """`fk`: joints -> TCP position in the target's frame; with it (and targets in the
        recording) a TCP error plot is shown too."""
        super().__init__(parent)
        self.setObjectName("replay-plots")
        self.timeline = timeline
        self.fk = fk if len(timeline.target_t) else None
        self.start = timeline.start
        self.centre: float | None = None  # session time the drawn data are centred on
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.plots = {"joints": _plot("Joints (commanded)", "deg"),
                      "gripper": _plot("Gripper", "profile units"),
                      "cycle_ms": _plot("Cycle time", "ms")}
        if self.fk is not None:
            self.plots["tcp_error_mm"] = _plot("TCP error", "mm")
        self.curves: dict[str, pg.PlotCurveItem] = {}
        first = None
        for name, plot in self.plots.items():
            plot.setObjectName(f"replay-plot-{name}")
            layout.addWidget(plot)
            if first is None:
                first = plot
            else:
                plot.setXLink(first)
        for j, joint in enumerate(timeline.joint_names):
            self._curve("joints", f"joint:{joint}", JOINT_COLOURS[j % len(JOINT_COLOURS)])
        self._curve("gripper", "gripper", "#2ca02c")
        self._curve("gripper", "gripper_reported", "#bbbbbb")
        self._curve("cycle_ms", "cycle_ms", "#1f77b4")
        if self.fk is not None:
            self._curve("tcp_error_mm", "tcp_error_mm", "#d62728")
        self.cursors = {name: pg.InfiniteLine(angle=90, movable=False, pen=pg.mkPen("#ffcc00", width=1))
                        for name in self.plots}
        for name, line in self.cursors.items():
            self.plots[name].addItem(line)

    def _curve(self, plot: str, name: str, colour: str) -> None:
        # A bare curve item and a 1 px cosmetic pen: the cheap way to draw (see plots_panel.py).
        curve = pg.PlotCurveItem(pen=pg.mkPen(colour, width=1))
        self.plots[plot].addItem(curve)
        self.curves[name] = curve

    def follow(self, t: float) -> bool:
        """Put the cursor at t; re-cut the data if t left the middle of the drawn window.
        True if it did (fk may have moved the arm it computes with)."""
        recut = self.centre is None or abs(t - self.centre) > RECUT_S
        if recut:
            self._recut(t)
        x = t - self.start
        for line in self.cursors.values():
            line.setValue(x)
        return recut

    def _recut(self, t: float) -> None:
        self.centre = t
        # Twice the shown width: no edge shows while the playhead wanders before the next re-cut.
        traces = self.timeline.window(t - WINDOW_S, t + WINDOW_S, MAX_POINTS, fk=self.fk)
        ts, q = traces["joints"]
        for j, joint in enumerate(self.timeline.joint_names):
            self.curves[f"joint:{joint}"].setData(ts - self.start, np.degrees(q[:, j]))
        for name in ("gripper", "gripper_reported", "cycle_ms", "tcp_error_mm"):
            if name not in traces:
                continue
            ts, values = traces[name]
            self.curves[name].setData(ts - self.start, values, connect="finite")
        x = t - self.start
        self.plots["joints"].setXRange(x - WINDOW_S / 2, x + WINDOW_S / 2, padding=0)

    def points(self, name: str) -> int:
        x, _ = self.curves[name].getData()
        return 0 if x is None else len(x)

    def curve_data(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        x, y = self.curves[name].getData()
        return (np.empty(0), np.empty(0)) if x is None else (x, y)
