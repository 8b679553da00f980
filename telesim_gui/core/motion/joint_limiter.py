"""Per-joint motion limits: position limits with margin, velocity and acceleration caps, and
braking curves, so the arm slows down near a limit or a target instead of stopping dead. Where
the caps bind, the joints change speed together (one share of each one's change), so the arm
keeps to the motion they make together instead of each joint going its own way.

Works in steps of the pipeline period `dt`. The braking bound is the discrete-time one: the
fastest speed from which decelerating at the cap, one step at a time, stops within a distance.
"""

from __future__ import annotations

import math

import numpy as np

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.motion.fastmath import clip

FEEDBACK_SHARE = 0.5
FEEDFORWARD_TAU_S = 0.02
# A target unchanged for longer than this has stopped (a tracker sends every 11 ms at 90 Hz):
# its last velocity must not be fed forward any more, or the arm would settle beside it.
FEEDFORWARD_HOLD_S = 0.03


def braking_speed(distance, accel, dt):
    """A speed that can still stop within `distance` decelerating at `accel` per step.

    The exact discrete bound is a·dt·(√(1/4 + 2d/(a·dt²)) − 1/2) when v is a whole number of
    a·dt steps; in between it overshoots by up to a few µm, so 3/4 is used instead (checked
    numerically from 0.1 µm to 1 m in the tests)."""
    distance = np.maximum(distance, 0.0)
    return np.maximum(accel * dt * (np.sqrt(0.25 + 2.0 * distance / (accel * dt * dt)) - 0.75), 0.0)


def _braking(distance: float, accel: float, dt: float) -> float:
    """braking_speed() on one float (the same formula, operation for operation)."""
    distance = 0.0 if distance < 0.0 else distance
    v = accel * dt * (math.sqrt(0.25 + 2.0 * distance / (accel * dt * dt)) - 0.75)
    return 0.0 if v < 0.0 else v


# numpy's minimum, maximum, clip and sign on floats: a NaN in x comes out as NaN, and an equal
# pair gives x, as numpy's do.
def _min(x: float, bound: float) -> float:
    return bound if bound < x else x


def _max(x: float, bound: float) -> float:
    return bound if bound > x else x


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if lo > x else (hi if hi < x else x)


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else x))


class JointLimiter:
    def __init__(self, profile: RobotProfile, dt: float):
        joints = profile.arm.joints
        margin = profile.safety.joint_margin
        self.dt = dt
        self.lower = np.array([j.lower for j in joints]) + margin
        self.upper = np.array([j.upper for j in joints]) - margin
        mid = (self.lower + self.upper) / 2
        bad = self.lower > self.upper  # a margin wider than the range: pin the joint mid-range
        self.lower[bad] = self.upper[bad] = mid[bad]
        self.vmax = np.array([j.velocity for j in joints])
        self.amax = np.array([j.acceleration for j in joints])
        self.speed_scale = profile.safety.speed_scale
        self.prev_target: np.ndarray | None = None
        self.v_ff = np.zeros(len(joints))
        self.cycles_since_change = 0

    def step(self, q, v, q_target, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """One period towards a (moving) q_target: (q, v) after it, inside every cap.

        The target's own velocity is fed forward, and the gap is closed no faster than it can
        be braked: a target moving within the caps is followed without lag, one moving faster
        is followed at the caps, and nothing overshoots a limit. Where the joints cannot all
        make their change of speed this period, every joint makes the same share of its own
        (see _wanted).
        """
        q_target = np.asarray(q_target, dtype=float)
        target = q_target.tolist()
        self._feed_forward(q_target, target)
        q, v = np.asarray(q, dtype=float).tolist(), np.asarray(v, dtype=float).tolist()
        wanted, share = self._wanted(q, v, target, scale)
        # Joint by joint on Python floats: for 6 or 7 joints numpy's ~0.5 µs a call is most of
        # the cost (60 calls a cycle). Comparisons written so that a NaN flows through as
        # numpy's would.
        dt = self.dt
        q_out, v_out = [], []
        for qi, vi, (v_des, up, down, step, lo, hi) in zip(q, v, wanted, strict=True):
            if share < 1.0:
                # The limits' braking curves again: a joint braking for its limit keeps its
                # whole cap for it, whatever the others need (safety before coordination).
                v_des = _max(_min(vi + share * (v_des - vi), up), -down)
            q_new = _clip(qi + _clip(v_des, vi - step, vi + step) * dt, lo, hi)
            q_out.append(q_new)
            v_out.append((q_new - qi) / dt)
        return np.array(q_out), np.array(v_out)

    def _feed_forward(self, q_target: np.ndarray, target: list) -> None:
        """Update v_ff, the target's velocity fed forward.

        Targets change when a sample arrives (90 Hz from a VR tracker), not every cycle: the
        target's velocity is its last change over the time that change took, held between
        samples — per cycle it would be a spike then zeros, and the arm would lag behind."""
        dt = self.dt
        self.cycles_since_change += 1
        if self.prev_target is None:
            self.v_ff = np.zeros_like(q_target)
        elif target != (prev := self.prev_target.tolist()):  # (a NaN is never equal: a change)
            # Smoothed over ~20 ms: each new tracker sample also carries its jitter. (Measured
            # against it on a novice's carry: a least-squares line over 60-100 ms or a critically
            # damped filter of 10-30 ms shook the held cube as hard; slower ones, 80-120 ms,
            # less, but trailed the figure-8 by 3-5 mm against 1. The shaking was the caps': _wanted.)
            span = self.cycles_since_change * dt
            alpha = float(1.0 - np.exp(-self.cycles_since_change * dt / FEEDFORWARD_TAU_S))
            self.v_ff = np.array([f + alpha * ((t - b) / span - f) for t, b, f in zip(target, prev, self.v_ff.tolist(),
                                                                                   strict=True)])
            self.cycles_since_change = 0
        elif self.cycles_since_change * dt > FEEDFORWARD_HOLD_S:
            self.v_ff = np.zeros_like(q_target)
        self.prev_target = q_target.copy()

    def _wanted(self, q: list, v: list, target: list, scale: float) -> tuple[list, float]:
        """Each joint's wanted speed with the braking bounds of its limits and what step() needs
        besides, (v_des, up, down, a·dt, lower, upper); and the one share of their changes of
        speed that keeps every joint within its acceleration cap.

        Coordinated, not clipped joint by joint: where the target needs more acceleration than
        the caps give (a novice's carry on the UR3 asked its elbow for 11-14 rad/s², its cap
        8), clipping each joint alone breaks the motion they make together, and the hand swings
        off the target's path. That swing is what shook cubes out of the T42 (a carry's fitted
        6.2 m/s² from a target at 2; coordinated, 3.7)."""
        dt = self.dt
        scale_v, fb_share = self.speed_scale, FEEDBACK_SHARE
        wanted, share = [], 1.0
        for qi, vi, ti, ffi, cap, ai, lo, hi in zip(q, v, target, self.v_ff.tolist(), self.vmax.tolist(),
                                                    self.amax.tolist(), self.lower.tolist(), self.upper.tolist(),
                                                    strict=True):
            vmax = cap * scale_v
            ff = _clip(ffi, -vmax, vmax)
            err = ti - qi
            gap = abs(err)
            # The gap closes along a braking curve at half the cap: the other half is left for
            # the target's own acceleration, or a target accelerating near the cap makes the arm
            # overshoot and swing (seen on Baxter, whose caps are 4 rad/s²).
            v_fb = _sign(err) * _min(gap / dt, _braking(gap, fb_share * ai, dt))
            # `scale` (< 1 inside a plane's slow band) slows the motion itself, not just the caps:
            # a hand moving at a tenth of the caps must slow down near a plane too.
            v_des = _clip((ff + v_fb) * scale, -vmax, vmax)
            up, down = _braking(hi - qi, ai, dt), _braking(qi - lo, ai, dt)
            v_des = _max(_min(v_des, up), -down)
            change, step = abs(v_des - vi), ai * dt
            wanted.append((v_des, up, down, step, lo, hi))
            if change > step and step / change < share:  # (a NaN joint sets no share: it is NaN anyway)
                share = step / change
        return wanted, share

    def forget_target(self) -> None:
        """The target jumps (re-engaged, another source): do not read its jump as a velocity."""
        self.prev_target = None
        self.cycles_since_change = 0

    def brake(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """One period of stopping along the current direction (every joint slows in proportion,
        so the arm stays on the path whose end point was checked)."""
        speed = np.abs(v)
        moving = speed > 1e-12
        if not moving.any():
            return q.copy(), np.zeros_like(v)
        k = max(0.0, 1.0 - float(np.min(self.amax[moving] * self.dt / speed[moving])))
        v_new = v * k
        v_new = np.minimum(v_new, braking_speed(self.upper - q, self.amax, self.dt))
        v_new = np.maximum(v_new, -braking_speed(q - self.lower, self.amax, self.dt))
        q_new = clip(q + v_new * self.dt, self.lower, self.upper)
        return q_new, (q_new - q) / self.dt

    def stop_point(self, q, v) -> np.ndarray:
        """Where proportional braking from (q, v) comes to rest."""
        speeds = [abs(x) for x in np.asarray(v, dtype=float).tolist()]
        if not any(s > 1e-12 for s in speeds):
            return q.copy()
        # The longest of the joints' stopping times (on floats, as np.max: a NaN wins).
        t_stop = 0.0
        for i, (s, a) in enumerate(zip(speeds, self.amax.tolist(), strict=True)):
            t = s / (2 * a)
            if i == 0 or t > t_stop or t != t:
                t_stop = t
            if t_stop != t_stop:
                break
        return q + v * (t_stop + self.dt / 2)
