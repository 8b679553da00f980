"""Live plots of the last 30 s: latency, tracking error and gripper load, from Telemetry.

The pipeline writes 500 points a second; no dock is 15 000 pixels wide, and drawing them all
would cost the GUI thread tens of ms per refresh. So each refresh keeps one point per bucket of
n samples — the bucket's largest value, not every n-th sample: a one-cycle latency spike is what
the experimenter must see, and a stride would hide it n - 1 times in n.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QHBoxLayout, QWidget

from telesim_gui.core.teleop.telemetry import Telemetry

REFRESH_MS = 500  # 2 Hz: the GUI thread shares the interpreter with the 500 Hz pipeline
MAX_POINTS = 600  # per trace: about one per horizontal pixel of a dock; painting costs per point
PLOTS = (("latency_ms", "Latency", "ms", "#1f77b4", None),
         ("tracking_mm", "Tracking error", "mm", "#d62728", None),
         ("gripper_load_pct", "Gripper load", "%", "#2ca02c", (0.0, 100.0)))


def nice_ceiling(value: float) -> float:
    """The next 1, 2 or 5 × 10ⁿ at or above value: the y axis only changes in steps, so its
    ticks (pure-Python work in pyqtgraph) are not recomputed on every refresh."""
    if not np.isfinite(value) or value <= 0:
        return 1.0
    exponent = math.floor(math.log10(value))
    for step in (1.0, 2.0, 5.0, 10.0):
        if step * 10**exponent >= value:
            return step * 10**exponent
    return 10.0 ** (exponent + 1)


def bucket_size(telemetry: Telemetry, max_points: int = MAX_POINTS) -> int:
    """How many samples per plotted point, so a full window has at most `max_points`."""
    return max(1, math.ceil(telemetry.capacity / max_points))


def peak_decimate(t: np.ndarray, values: dict[str, np.ndarray], n: int):
    """One point per n samples: the bucket's newest time and largest value (NaN only if every
    value in it is NaN, so a released clutch still shows as a gap in the tracking error).

    Buckets are aligned to the newest sample, which is always drawn; the oldest few samples
    that do not fill a bucket are at the 30 s edge and are left out.
    """
    start = len(t) % n
    t = t[start:][n - 1::n]
    return t, {k: np.fmax.reduce(v[start:].reshape(-1, n), axis=1) for k, v in values.items()}


class PlotsPanel(QWidget):
    def __init__(self, telemetry: Telemetry, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("plots-panel")
        self.telemetry = telemetry
        self.bucket = bucket_size(telemetry)
        self._drawn_until = float("nan")
        self.refresh_ms = float("nan")  # the last refresh's cost, for the status bar and tests
        layout = QHBoxLayout(self)  # side by side: a short strip under the twin view
        layout.setContentsMargins(0, 0, 0, 0)
        self.plots: dict[str, pg.PlotWidget] = {}
        self.curves: dict[str, pg.PlotCurveItem] = {}
        self._fixed = {trace: y_range is not None for trace, *_rest, y_range in PLOTS}
        self._y_top = {trace: (y_range or (0.0, 1.0))[1] for trace, *_rest, y_range in PLOTS}
        first = None
        for trace, title, unit, colour, y_range in PLOTS:
            plot = pg.PlotWidget()
            plot.setObjectName(f"plot-{trace}")
            plot.setTitle(title)
            plot.setLabel("left", unit)
            plot.setLabel("bottom", "s")
            plot.showGrid(x=True, y=True, alpha=0.2)
            plot.setXRange(-telemetry.window_s, 0.0, padding=0)
            plot.setMouseEnabled(x=False, y=True)
            plot.hideButtons()
            plot.enableAutoRange(axis="y", enable=False)
            plot.setYRange(*(y_range or (0.0, 1.0)), padding=0.02)
            if first is None:
                first = plot
            else:
                plot.setXLink(first)
            # A bare curve item: PlotDataItem's extra bookkeeping doubles the cost of setData.
            # A cosmetic 1 px pen: wider ones are stroked as polygons, several times slower.
            curve = pg.PlotCurveItem(pen=pg.mkPen(colour, width=1))
            plot.addItem(curve)
            self.curves[trace] = curve
            self.plots[trace] = plot
            layout.addWidget(plot)
        self.timer = QTimer(self)
        self.timer.setInterval(REFRESH_MS)
        self.timer.timeout.connect(self.refresh)
        self.timer.start()

    def stop(self) -> None:
        """Stop polling (the docks call it before deleting the panel; the model may be gone)."""
        self.timer.stop()

    def points(self, trace: str) -> int:
        """How many points the trace's curve holds now."""
        x, _ = self.curves[trace].getData()
        return 0 if x is None else len(x)

    def refresh(self) -> None:
        if not self.isVisible():  # a closed dock costs nothing
            return
        began = time.perf_counter()
        t, values = self.telemetry.traces()  # all of them: the buckets need every sample
        if len(t) < self.bucket or t[-1] == self._drawn_until:
            return  # nothing new (a stopped pipeline): do not repaint the same picture
        self._drawn_until = t[-1]
        t, values = peak_decimate(t, values, self.bucket)
        x = t - t[-1]  # seconds before the newest command: "now" is the right edge
        for trace, curve in self.curves.items():
            # "finite": tracking error is NaN while released, drawn as a gap and not a line to 0.
            curve.setData(x, values[trace], connect="finite")
            if not self._fixed[trace]:
                finite = values[trace][np.isfinite(values[trace])]
                top = nice_ceiling(float(finite.max())) if finite.size else 1.0
                if top != self._y_top[trace]:
                    self._y_top[trace] = top
                    self.plots[trace].setYRange(0.0, top, padding=0.02)
        self.refresh_ms = (time.perf_counter() - began) * 1000
