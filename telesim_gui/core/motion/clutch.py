"""The clutch: binds the hand to the TCP on engage, so engaging never moves the arm.

On the rising edge of `engage` the current hand pose and the current TCP pose are remembered;
from then on the TCP target is the bound TCP pose moved by the hand's motion since engage
(positions scaled by `scale`, rotations applied in the world frame). Disengaging, a jump or
the watchdog release it; only a fresh rising edge binds again.

A rising edge seen while binding is not allowed (a hold: the E-stop, the real robot holding) is
spent, not kept: when the hold clears, an engage still held from before — or pressed during the
hold — does not bind. Only an engage that starts after the hold ended does (ISO 10218-1: a
protective stop is left by a deliberate action, never by the hold going away).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.transforms import quat_multiply_floats


@dataclass
class Binding:
    hand_position: np.ndarray
    hand_orientation: np.ndarray
    tcp_position: np.ndarray
    tcp_orientation: np.ndarray


class ClutchState:
    def __init__(self, scale: float = 1.0):
        self.scale = scale
        self.binding: Binding | None = None
        self.released_by = ""  # why the clutch let go ("jump", "watchdog", …), until re-engaged
        self._button = False  # the last engage value seen: edges, not levels, bind

    @property
    def engaged(self) -> bool:
        return self.binding is not None

    def binds_on(self, engage: bool, allowed: bool = True) -> bool:
        """Would update(engage, …) bind? The caller then needs the TCP pose, otherwise not."""
        return engage and not self._button and allowed

    def update(self, engage: bool, hand_p, hand_q, tcp_p=None, tcp_q=None, allowed: bool = True) -> None:
        """`allowed`: False while a hold forbids binding; an edge seen then is spent."""
        rising = engage and not self._button
        self._button = engage
        if not engage:
            self.binding = None
            self.released_by = ""
        elif rising and allowed:
            self.binding = Binding(np.array(hand_p, float), np.array(hand_q, float),
                                   np.array(tcp_p, float), np.array(tcp_q, float))
            self.released_by = ""

    def release(self, why: str) -> None:
        """Let go until the user presses engage again (a held button must be released first)."""
        if self.binding is not None:
            self.binding = None
            self.released_by = why

    def target(self, hand_p, hand_q) -> tuple[np.ndarray, np.ndarray]:
        b = self.binding
        assert b is not None
        # On floats (the 500 Hz loop): the same element-wise operations as on arrays, so the
        # same results bit for bit; numpy's per-call cost was most of this function's time.
        s = self.scale
        (tx, ty, tz), (hx, hy, hz) = b.tcp_position.tolist(), b.hand_position.tolist()
        px, py, pz = np.asarray(hand_p, dtype=float).tolist()
        position = np.array((tx + s * (px - hx), ty + s * (py - hy), tz + s * (pz - hz)))
        cx, cy, cz, cw = b.hand_orientation.tolist()
        delta = quat_multiply_floats(hand_q, (-cx, -cy, -cz, cw))
        x, y, z, w = quat_multiply_floats(delta, b.tcp_orientation)
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        if norm == 0.0 or norm != norm:
            # Divided as an array: a zero quaternion (the naive baseline follows garbage samples)
            # gives NaN as numpy does, not a ZeroDivisionError.
            return position, np.array((x, y, z, w)) / norm
        return position, np.array((x / norm, y / norm, z / norm, w / norm))
