"""Per-joint motion limits: position limits with margin, velocity and acceleration caps, and
braking curves, so the arm slows down near a limit or a target instead of stopping dead.

Works in steps of the pipeline period `dt`. The braking bound is the discrete-time one: the
fastest speed from which decelerating at the cap, one step at a time, stops within a distance.
"""

from __future__ import annotations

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
        is followed at the caps, and nothing overshoots a limit.
        """
        dt, a = self.dt, self.amax
        vmax = self.vmax * self.speed_scale
        # Targets change when a sample arrives (90 Hz from a VR tracker), not every cycle: the
        # target's velocity is its last change over the time that change took, held between
        # samples — per cycle it would be a spike then zeros, and the arm would lag behind.
        q_target = np.asarray(q_target, dtype=float)
        self.cycles_since_change += 1
        if self.prev_target is None:
            self.v_ff = np.zeros_like(q_target)
        elif np.any(q_target != self.prev_target):
            # Smoothed over ~20 ms: each new tracker sample also carries its jitter, and fed
            # forward raw that jitter would become velocity.
            measured = (q_target - self.prev_target) / (self.cycles_since_change * dt)
            alpha = 1.0 - np.exp(-self.cycles_since_change * dt / FEEDFORWARD_TAU_S)
            self.v_ff = self.v_ff + alpha * (measured - self.v_ff)
            self.cycles_since_change = 0
        elif self.cycles_since_change * dt > FEEDFORWARD_HOLD_S:
            self.v_ff = np.zeros_like(q_target)
        self.prev_target = q_target.copy()
        v_ff = clip(self.v_ff, -vmax, vmax)
        err = q_target - q
        # The gap closes along a braking curve at half the cap: the other half is left for
        # the target's own acceleration, or a target accelerating near the cap makes the arm
        # overshoot and swing (seen on Baxter, whose caps are 4 rad/s²).
        v_fb = np.sign(err) * np.minimum(np.abs(err) / dt, braking_speed(np.abs(err), FEEDBACK_SHARE * a, dt))
        # `scale` (< 1 inside a plane's slow band) slows the motion itself, not just the caps:
        # a hand moving at a tenth of the caps must slow down near a plane too.
        v_des = clip((v_ff + v_fb) * scale, -vmax, vmax)
        v_des = np.minimum(v_des, braking_speed(self.upper - q, a, dt))
        v_des = np.maximum(v_des, -braking_speed(q - self.lower, a, dt))
        v_new = clip(v_des, v - a * dt, v + a * dt)
        q_new = clip(q + v_new * dt, self.lower, self.upper)
        return q_new, (q_new - q) / dt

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
        speed = np.abs(v)
        if not (speed > 1e-12).any():
            return q.copy()
        t_stop = float(np.max(speed / (2 * self.amax))) + self.dt / 2
        return q + v * t_stop
