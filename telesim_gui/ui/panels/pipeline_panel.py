"""How the motion pipeline is doing: rate, timing, holds, rejected samples, watchdog, E-stop.

It reads one PipelineStatus snapshot per refresh from a function, so it works the same on a
live TeleopController (`controller.status`) as on a recorded or made-up status in a test.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFormLayout, QLabel, QWidget

from telesim_gui.core.teleop.controller import PipelineStatus
from telesim_gui.ui.panels.widgets import start_polling

POLL_MS = 250  # 4 Hz: slow enough to read a number, fast enough to see a hold come and go
ROWS = (("running", "Pipeline"), ("rate", "Rate"), ("cycle", "Cycle time p99"),
        ("latency", "Latency p50 / p99"), ("engaged", "Clutch"), ("estop", "E-stop"),
        ("holds", "Holds"), ("hold_reason", "Holding because"), ("rejected", "Rejected samples"),
        ("watchdog", "Watchdog"), ("overruns", "Overruns"), ("scheduling", "Scheduling"))
ALARM = "color: #b00020; font-weight: bold;"


def ms(value: float) -> str:
    return "—" if math.isnan(value) else f"{value:.2f} ms"


def rejected_text(rejected: dict[str, int]) -> str:
    """Worst first: the reason with most rejections is the one to look into."""
    seen = sorted(((reason, n) for reason, n in rejected.items() if n), key=lambda kv: (-kv[1], kv[0]))
    return ", ".join(f"{reason} {n}" for reason, n in seen) if seen else "none"


def describe(s: PipelineStatus) -> dict[str, tuple[str, bool]]:
    """Each row's text, and whether it is an alarm the experimenter must see."""
    running = "stopped: " + s.error if s.error else ("running" if s.running else "not running")
    return {
        "running": (running, bool(s.error)),
        "rate": (f"{s.rate_hz:.0f} Hz", False),
        "cycle": (ms(s.cycle_p99_ms), False),
        "latency": (f"{ms(s.latency_p50_ms)} / {ms(s.latency_p99_ms)}", False),
        "engaged": ("homing" if s.homing else "engaged" if s.engaged else "released", False),
        "estop": ("LATCHED" if s.estopped else "clear", s.estopped),
        "holds": (str(s.holds), False),
        "hold_reason": (s.hold_reason or "—", False),
        "rejected": (rejected_text(s.rejected), False),
        "watchdog": (s.watchdog + (f" ({s.watchdog_trips} trips)" if s.watchdog_trips else ""),
                     s.watchdog == "tripped"),
        "overruns": (str(s.overruns), False),
        "scheduling": (s.scheduling or "—", False),
    }


class PipelinePanel(QWidget):
    def __init__(self, status_fn: Callable[[], PipelineStatus], parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("pipeline-panel")
        self.status_fn = status_fn
        form = QFormLayout(self)
        self.values: dict[str, QLabel] = {}
        for key, title in ROWS:
            label = QLabel()
            label.setObjectName(f"pipeline-{key}")
            label.setWordWrap(True)
            label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
            self.values[key] = label
            form.addRow(title, label)
        self.timer = start_polling(self, POLL_MS, self.poll)

    def stop(self) -> None:
        """Stop polling (the docks call it before deleting the panel; the model may be gone)."""
        self.timer.stop()

    def text(self, key: str) -> str:
        return self.values[key].text()

    def poll(self) -> None:
        for key, (text, alarm) in describe(self.status_fn()).items():
            label = self.values[key]
            label.setText(text)
            if label.property("alarm") != alarm:  # restyling re-polishes: only on a change
                label.setProperty("alarm", alarm)
                label.setStyleSheet(ALARM if alarm else "")
