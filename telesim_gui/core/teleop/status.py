"""What the window shows of a running pipeline: one frozen PipelineStatus, built from values the
loop replaces whole or from its rings (core/motion/ring.py), so any thread may build it while the
loop runs (a stress test reads it from several threads at once: tests/teleop/test_shared_state.py).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from telesim_gui.core.task.assist.assisted_source import AssistState

FIGURES_EVERY_S = 0.25  # how often the percentiles are recomputed


@dataclass(frozen=True)
class PipelineStatus:
    running: bool = False
    rate_hz: float = 0.0
    cycle_p99_ms: float = float("nan")
    latency_p50_ms: float = float("nan")
    latency_p99_ms: float = float("nan")
    engaged: bool = False
    estopped: bool = False
    homing: bool = False
    hold_reason: str = ""
    holds: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    watchdog: str = "waiting"  # waiting | ok | tripped
    watchdog_trips: int = 0
    overruns: int = 0
    error: str | None = None
    cycles: int = 0
    scheduling: str = ""  # how the loop's thread is scheduled (real-time or why not)
    operator_enabled: bool = False  # the window's Engage gate, as the pipeline has it
    assist: AssistState = field(default_factory=AssistState)  # what the twin does for the operator


SAFETY, GRIPPER = "safety", "gripper"  # the parts of the live limits, each shown by a panel of its own


@dataclass(frozen=True)
class LimitsResult:
    applied: bool
    message: str
    running: object = None  # the RobotProfile the pipeline runs after judging (to revert to)
    part: str = SAFETY  # what the edit judged was about: SAFETY (arm, planes, caps, box) or GRIPPER


def edited_part(running: dict, edited: dict) -> str:
    """What an edit of a profile (both as model_dump() dicts) was about: GRIPPER when only the
    gripper's settings differ; else SAFETY, which also takes an edit of both (a saved dialog)."""
    rest = {key for key in running.keys() | edited.keys() if key != GRIPPER}
    only_gripper = all(running.get(key) == edited.get(key) for key in rest)
    return GRIPPER if only_gripper and running.get(GRIPPER) != edited.get(GRIPPER) else SAFETY


class StatusFigures:
    """Rate and percentiles, recomputed a few times a second: this runs in the pipeline's process,
    and every millisecond here is interpreter lock the loop waits on."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._rate_mark: tuple[float, int] | None = None
        self._rate = 0.0
        self._figures_at = -np.inf
        self._figures = (float("nan"),) * 3

    def rate(self, cycles: int, now: float) -> float:
        with self._lock:
            if self._rate_mark is None:
                self._rate_mark = (now, cycles)
            elif now - self._rate_mark[0] > 0.2:
                self._rate = (cycles - self._rate_mark[1]) / (now - self._rate_mark[0])
                self._rate_mark = (now, cycles)
            return self._rate

    def percentiles(self, runner, now: float) -> tuple[float, float, float]:
        with self._lock:
            if now - self._figures_at > FIGURES_EVERY_S:
                cycles_ms = runner.cycle_s.newest(1000) * 1000
                latency_ms = runner.latency_s.newest(200) * 1000
                self._figures = (_pct(cycles_ms, 99), _pct(latency_ms, 50), _pct(latency_ms, 99))
                self._figures_at = now
            return self._figures


def _pct(values: np.ndarray, q: float) -> float:
    values = values[np.isfinite(values)]
    return float(np.percentile(values, q)) if len(values) else float("nan")


def pipeline_status(c) -> PipelineStatus:
    """The status of TeleopController `c`, from any thread."""
    pl, runner = c.pipeline, c.runner
    now = time.monotonic()
    rate = c.figures.rate(runner.cycles, now)
    cycle_p99, latency_p50, latency_p99 = c.figures.percentiles(runner, now)
    last = c.latest.get()
    released_by = pl.clutch.released_by
    watchdog = ("waiting" if pl.watchdog.last_valid is None
                else "tripped" if "no valid sample" in released_by else "ok")
    estopped = c.estop.latched
    hold = "E-stop" if estopped else (last.hold_reason if last else "")
    return PipelineStatus(
        running=runner.started_at is not None and runner.stopped_at is None,
        rate_hz=rate, cycle_p99_ms=cycle_p99, latency_p50_ms=latency_p50, latency_p99_ms=latency_p99,
        engaged=bool(last and last.engaged) and not estopped, estopped=estopped, homing=pl.homing,
        hold_reason=hold, holds=pl.counters.holds,
        rejected=dict(pl.counters.rejected), watchdog=watchdog, watchdog_trips=pl.counters.watchdog_trips,
        overruns=runner.overruns, error=runner.error, cycles=runner.cycles,
        scheduling=runner.scheduling, operator_enabled=pl.operator_enabled, assist=c.assist.state)
