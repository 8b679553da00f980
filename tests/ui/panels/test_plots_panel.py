"""The plots draw what Telemetry recorded, within the last 30 s, cheaply."""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from telesim_gui.core.teleop.telemetry import Telemetry
from telesim_gui.ui.panels import PlotsPanel
from telesim_gui.ui.panels.plots_panel import MAX_POINTS

from .conftest import show


def test_plots_draw_points_after_the_controller_records(qtbot, controller):
    panel = show(qtbot, PlotsPanel(controller.telemetry))
    qtbot.waitUntil(lambda: panel.points("latency_ms") > 0, timeout=3000)
    x, _ = panel.curves["latency_ms"].getData()
    assert x[-1] == 0.0 and x[0] >= -30.0
    assert panel.points("gripper_load_pct") == panel.points("latency_ms")


def full_telemetry() -> Telemetry:
    telemetry = Telemetry(500.0)
    rng = np.random.default_rng(1)
    for k in range(telemetry.capacity + 500):  # wrapped around once: the ring's worst case
        telemetry.record(k / 500.0, 3 + rng.random(), np.nan if k % 2000 < 300 else rng.random(), 30.0)
    return telemetry


def test_a_one_cycle_latency_spike_survives_decimation(qtbot):
    telemetry = Telemetry(500.0)
    for k in range(5000):
        telemetry.record(k / 500.0, 50.0 if k == 2500 else 3.0, np.nan, 30.0)
    panel = show(qtbot, PlotsPanel(telemetry))
    panel.refresh()
    x, y = panel.curves["latency_ms"].getData()
    assert len(x) < 5000 / 10
    assert np.max(y) == 50.0  # a stride of every n-th sample would have skipped it
    assert x[np.argmax(y)] == pytest.approx(-5.0, abs=panel.bucket / 500.0)
    assert np.all(np.isnan(panel.curves["tracking_mm"].getData()[1]))  # released: a gap, not 0


def test_a_full_window_is_decimated_and_refreshes_in_under_2_ms(qtbot):
    panel = show(qtbot, PlotsPanel(full_telemetry()))
    panel.timer.stop()
    costs = []
    newest = panel.telemetry.traces()[0][-1]
    for k in range(1, 31):
        panel.telemetry.record(newest + k / 500.0, 3.0, 0.5, 30.0)  # something new each time, as live
        panel.refresh()
        costs.append(panel.refresh_ms)
    assert 0 < panel.points("tracking_mm") <= MAX_POINTS + 1
    x, _ = panel.curves["tracking_mm"].getData()
    assert x[0] >= -30.0 and x[-1] == 0.0
    assert statistics.median(costs) < 2.0, f"refresh costs {statistics.median(costs):.2f} ms"
