"""The pipeline panel shows what a status function reports, alarms included."""

from __future__ import annotations

from telesim_gui.core.teleop.controller import PipelineStatus
from telesim_gui.ui.panels import PipelinePanel
from telesim_gui.ui.panels.pipeline_panel import ALARM

from .conftest import show


def test_every_number_of_a_status_is_shown(qtbot):
    status = PipelineStatus(running=True, rate_hz=499.6, cycle_p99_ms=0.84, latency_p50_ms=3.21,
                            latency_p99_ms=7.5, engaged=False, estopped=True, hold_reason="E-stop",
                            holds=12, rejected={"nan": 3, "jump": 7, "tracking_lost": 0}, watchdog="tripped",
                            watchdog_trips=2, overruns=4, scheduling="real-time priority (SCHED_FIFO 40)")
    panel = show(qtbot, PipelinePanel(lambda: status))
    assert panel.text("rate") == "500 Hz"
    assert panel.text("cycle") == "0.84 ms"
    assert panel.text("latency") == "3.21 ms / 7.50 ms"
    assert panel.text("holds") == "12"
    assert panel.text("hold_reason") == "E-stop"
    assert panel.text("rejected") == "jump 7, nan 3"  # worst first, only reasons that occurred
    assert panel.text("watchdog") == "tripped (2 trips)"
    assert panel.text("overruns") == "4"
    assert panel.text("scheduling") == "real-time priority (SCHED_FIFO 40)"
    assert panel.text("estop") == "LATCHED"
    assert panel.values["estop"].styleSheet() == ALARM
    assert panel.values["holds"].styleSheet() == ""


def test_no_measurement_yet_is_a_dash_not_nan(qtbot):
    panel = show(qtbot, PipelinePanel(PipelineStatus))
    assert panel.text("cycle") == "—"
    assert panel.text("latency") == "— / —"
    assert panel.text("rejected") == "none"
    assert panel.text("running") == "not running"


def test_it_polls_a_running_controller(qtbot, controller):
    panel = show(qtbot, PipelinePanel(controller.status))
    # Measured, not the nominal 500 Hz: a loaded test machine runs the loop slower.
    qtbot.waitUntil(lambda: float(panel.text("rate").split()[0]) > 50, timeout=5000)
    assert panel.text("running") == "running"
    controller.trip_estop()
    qtbot.waitUntil(lambda: panel.text("estop") == "LATCHED")
    qtbot.waitUntil(lambda: panel.text("hold_reason") == "E-stop")
    controller.reset_estop()
    qtbot.waitUntil(lambda: panel.text("estop") == "clear")
