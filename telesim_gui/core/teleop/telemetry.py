"""Rolling traces for the live plots: latency, tracking error and gripper load, last 30 s.

Written by the pipeline's thread once per command (a few array stores, no allocation), read by
the window a few times a second as copies; a torn read at worst shows one stale point.
"""

from __future__ import annotations

import threading

import numpy as np

WINDOW_S = 30.0
TRACES = ("latency_ms", "tracking_mm", "gripper_load_pct")


class Telemetry:
    def __init__(self, rate_hz: float = 500.0, window_s: float = WINDOW_S):
        self.capacity = int(rate_hz * window_s) + 1
        self.window_s = window_s
        self._t = np.full(self.capacity, np.nan)
        self._values = {name: np.full(self.capacity, np.nan) for name in TRACES}
        self._next = 0
        self._count = 0
        self.total = 0  # samples ever recorded: where since() resumes
        self._lock = threading.Lock()

    def record(self, t: float, latency_ms: float, tracking_mm: float, gripper_load_pct: float) -> None:
        i = self._next
        self._t[i] = t
        self._values["latency_ms"][i] = latency_ms
        self._values["tracking_mm"][i] = tracking_mm
        self._values["gripper_load_pct"][i] = gripper_load_pct
        self._next = (i + 1) % self.capacity
        self._count = min(self._count + 1, self.capacity)
        self.total += 1

    def since(self, seen: int) -> tuple[int, np.ndarray, dict[str, np.ndarray]]:
        """(total, times, {trace: values}) of the samples recorded after the first `seen`."""
        total, i = self.total, self._next
        n = min(total - seen, self._count)
        order = np.r_[i - n:i] % self.capacity if n > 0 else np.array([], dtype=int)
        return total, self._t[order], {k: v[order] for k, v in self._values.items()}

    def extend(self, t: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Append samples recorded elsewhere (the pipeline's process), oldest first."""
        for k in range(len(t)):
            self.record(float(t[k]), *(float(values[name][k]) for name in TRACES))

    def traces(self, every: int = 1) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(times, {trace: values}) oldest first, the last window_s seconds, every n-th point."""
        with self._lock:
            n, i = self._count, self._next
            order = np.r_[i - n:i] % self.capacity if n else np.array([], dtype=int)
            t = self._t[order]
            values = {k: v[order] for k, v in self._values.items()}
        if len(t):
            keep = t >= t[-1] - self.window_s
            t = t[keep][::every]
            values = {k: v[keep][::every] for k, v in values.items()}
        return t, values
