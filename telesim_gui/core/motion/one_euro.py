"""One Euro filter for a pose (Casiez, Roussel & Vogel, CHI 2012).

A low-pass whose cutoff rises with speed: at rest the hand's tremor and the tracker's jitter are
smoothed away (min_cutoff), in a fast move the lag stays small (beta). Position is filtered per
axis; orientation as one quaternion, with the angular speed setting its cutoff and a slerp by the
resulting alpha. Rates come from the sample times, so an irregular stream is filtered correctly.
"""

from __future__ import annotations

import math

import numpy as np

from telesim_gui.core.config.profile import InputFilter

_TWO_PI = 2.0 * math.pi


ROTATION_LEVER_M = 0.1

def smoothing_factor(cutoff, dt: float):
    """alpha = 1 / (1 + tau/dt) with tau = 1 / (2π·cutoff); works on floats and arrays."""
    r = _TWO_PI * cutoff * dt
    return r / (r + 1.0)


def slerp(q0: np.ndarray, q1: np.ndarray, a: float) -> np.ndarray:
    """Unit quaternion a of the way from q0 to q1; both unit and in the same hemisphere."""
    c = min(1.0, float(q0 @ q1))
    if c > 0.9995:  # nearly equal: sin θ → 0, and the straight line is as good (and stable)
        q = q0 + a * (q1 - q0)
    else:
        theta = math.acos(c)
        q = (math.sin((1.0 - a) * theta) * q0 + math.sin(a * theta) * q1) / math.sin(theta)
    return q / math.sqrt(float(q @ q))  # renormalise so rounding never accumulates


class PoseFilter:
    """Stateful One Euro filter of (position, orientation); reset() before a new stream."""

    def __init__(self, params: InputFilter):
        self.enabled = params.enabled
        self.min_cutoff = float(params.min_cutoff)
        self.beta = float(params.beta)  # per m/s for position
        # One beta in the profile: for rotation it is taken per rad/s of a point a hand's width
        # (ROTATION_LEVER_M) from the wrist, or the tremor of a held controller (~1 rad/s of
        # angular jitter at 90 Hz) would open the cutoff all the way and pass straight through.
        self.beta_rotation = self.beta * ROTATION_LEVER_M
        self.d_cutoff = float(params.d_cutoff)
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None

    def _start(self, t: float, x: np.ndarray, q: np.ndarray):
        self._t = t
        self._x_raw = self._x_hat = x
        self._q_raw = self._q_hat = q
        self._dx_hat = np.zeros(3)
        self._w_hat = 0.0
        return x.copy(), q.copy()

    def filter(self, t: float, position, orientation) -> tuple[np.ndarray, np.ndarray]:
        if not self.enabled:
            return position, orientation
        x = np.array(position, dtype=float)
        q = np.array(orientation, dtype=float)
        # A non-finite value or a zero quaternion in the state would poison every later output:
        # never store one (the InputGuard should have caught it; this is the last line).
        values = [t, *x.tolist(), *q.tolist()]
        norm = math.hypot(*values[4:])
        if not (all(map(math.isfinite, values)) and norm > 0):
            return self._output() if self._t is not None else (x, q)
        q /= norm
        if self._t is None:
            return self._start(t, x, q)
        dt = t - self._t
        if dt <= 0:  # a resend or an out-of-order sample: nothing new to learn from it
            return self._output()
        a_d = smoothing_factor(self.d_cutoff, dt)

        # Position: the speed estimate (from consecutive raw samples, as in the authors'
        # reference code) is itself low-passed, then sets each axis's cutoff.
        self._dx_hat = self._dx_hat + a_d * ((x - self._x_raw) / dt - self._dx_hat)
        a = smoothing_factor(self.min_cutoff + self.beta * np.abs(self._dx_hat), dt)
        self._x_hat = self._x_hat + a * (x - self._x_hat)
        self._x_raw = x

        # Orientation: q and −q are one rotation; take the one nearest the output so the slerp
        # goes the short way and the output never flips hemisphere.
        if float(q @ self._q_hat) < 0:
            q = -q
        step = 2.0 * math.acos(min(1.0, abs(float(q @ self._q_raw))))
        self._w_hat += a_d * (step / dt - self._w_hat)
        a_q = smoothing_factor(self.min_cutoff + self.beta_rotation * self._w_hat, dt)
        self._q_hat = slerp(self._q_hat, q, a_q)
        self._q_raw = q

        self._t = t
        # Absurd but finite input (1e300 m, a 1e-300 s step) can overflow: start afresh from it.
        if not all(map(math.isfinite, [*self._x_hat.tolist(), *self._q_hat.tolist()])):
            return self._start(t, x, q)
        return self._output()

    def _output(self) -> tuple[np.ndarray, np.ndarray]:
        # Copies: a caller editing its result in place must not edit the filter's state.
        return self._x_hat.copy(), self._q_hat.copy()
