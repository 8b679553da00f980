"""The first safety gate: a bad pose sample is never followed (shared/specs/safety.md, items 6-7).

The guard looks at one sample at a time, in the robot frame (map it first, so the jump thresholds
are metres and degrees of robot motion), and says whether it may be followed. It never raises:
hostile input from a UDP stream becomes a counted rejection, not a crash.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from telesim_gui.core.motion.sample import PoseSample

# Reject reasons, also the keys of InputGuard.counts.
NON_FINITE = "non_finite"
BAD_QUATERNION = "bad_quaternion"
TIME_BACKWARDS = "time_backwards"
TRACKING_LOST = "tracking_lost"  # the tracker says valid=False: nothing wrong with the data path
BAD_GRIP = "bad_grip"
WRONG_SHAPE = "wrong_shape"  # position not 3 numbers, orientation not 4, or a field not a number
JUMP = "jump"  # counted too, though a jump is accepted

REASONS = (NON_FINITE, BAD_QUATERNION, TIME_BACKWARDS, TRACKING_LOST, BAD_GRIP, WRONG_SHAPE)
GRIP_TOLERANCE = 1e-6  # rounding in a sender's 0…1 scaling is clamped, anything past it rejected


class Kind(enum.Enum):
    ACCEPT = "accept"
    REJECT = "reject"
    JUMP = "jump"  # accepted as the new reference, but the caller must disengage the clutch


@dataclass(frozen=True, slots=True)
class Verdict:
    """What to do with one sample; `sample` is the cleaned one to use (None when rejected)."""

    kind: Kind
    reason: str | None = None
    sample: PoseSample | None = None
    detail: str = ""

    @property
    def followable(self) -> bool:
        """Only ACCEPT may move the robot: a JUMP's sample is the new reference, not a target."""
        return self.kind is Kind.ACCEPT


class InputGuard:
    """Checks pose samples; jumps are measured between consecutive *accepted* samples."""

    def __init__(self, max_jump_m: float = 0.05, max_jump_deg: float = 20.0,
                 quat_tolerance: float = 0.05):
        if not max_jump_m > 0 or not max_jump_deg > 0:
            raise ValueError("jump thresholds must be positive")
        if not 0 <= quat_tolerance < 1:
            raise ValueError("quat_tolerance must be in [0, 1): a zero quaternion must never pass")
        self.max_jump_m = float(max_jump_m)
        self.max_jump_deg = float(max_jump_deg)
        self.quat_tolerance = float(quat_tolerance)
        # Two unit quaternions are θ apart when |q1·q2| = cos(θ/2): compare dot products instead
        # of taking an arccos per sample.
        self._min_dot = math.cos(math.radians(self.max_jump_deg) / 2)
        self.counts: dict[str, int] = dict.fromkeys((*REASONS, JUMP), 0)
        self.reset()

    def reset(self) -> None:
        """Forget the reference (after a re-engage): the next good sample is never a jump."""
        self._last_t: float | None = None
        self._last_p = (0.0, 0.0, 0.0)
        self._last_q = (0.0, 0.0, 0.0, 1.0)

    def _reject(self, reason: str) -> Verdict:
        self.counts[reason] += 1
        return Verdict(Kind.REJECT, reason)

    def check(self, sample: PoseSample) -> Verdict:
        # An occluded tracker's numbers mean nothing; count it apart from corrupt data.
        if not sample.valid:
            return self._reject(TRACKING_LOST)
        try:
            p = np.array(sample.position, dtype=float)  # a copy: the caller may reuse its buffer
            q = np.array(sample.orientation, dtype=float)
            t = float(sample.t)
            grip = float(sample.grip)
        except (TypeError, ValueError, OverflowError):
            return self._reject(WRONG_SHAPE)
        if p.shape != (3,) or q.shape != (4,):
            return self._reject(WRONG_SHAPE)
        # Plain floats from here on: faster than numpy on 3-4 numbers, and overflow gives inf
        # silently instead of warnings.
        px, py, pz = p.tolist()
        qx, qy, qz, qw = q.tolist()
        if not all(map(math.isfinite, (px, py, pz, qx, qy, qz, qw, t, grip))):
            return self._reject(NON_FINITE)
        norm = math.hypot(qx, qy, qz, qw)  # hypot scales internally: no overflow for huge q
        if norm == 0.0 or abs(norm - 1.0) > self.quat_tolerance:
            return self._reject(BAD_QUATERNION)
        if not -GRIP_TOLERANCE <= grip <= 1.0 + GRIP_TOLERANCE:
            return self._reject(BAD_GRIP)
        if self._last_t is not None and t < self._last_t:  # equal t: a resend, allowed
            return self._reject(TIME_BACKWARDS)

        qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
        kind, detail = Kind.ACCEPT, ""
        if self._last_t is not None:
            lx, ly, lz = self._last_p
            dist = math.hypot(px - lx, py - ly, pz - lz)
            ax, ay, az, aw = self._last_q
            dot = abs(qx * ax + qy * ay + qz * az + qw * aw)  # abs: q and −q are one rotation
            if dist > self.max_jump_m or dot < self._min_dot:
                kind = Kind.JUMP
                self.counts[JUMP] += 1
                angle = math.degrees(2 * math.acos(min(1.0, dot)))
                detail = f"jump of {dist * 100:.1f} cm / {angle:.1f}°"
        self._last_t, self._last_p, self._last_q = t, (px, py, pz), (qx, qy, qz, qw)
        q[:] = qx, qy, qz, qw
        clean = replace(sample, t=t, position=p, orientation=q, grip=min(1.0, max(0.0, grip)))
        return Verdict(kind, JUMP if kind is Kind.JUMP else None, clean, detail)
