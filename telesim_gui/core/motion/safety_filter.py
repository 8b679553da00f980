"""The last stage for every command from every source: limits, caps, planes, table, self.

A command is released only if the arm could still brake to a stop from it without any link
crossing a plane, touching the table or an obstacle or itself, or the TCP leaving the workspace
(joint limits are kept by the limiter's braking curves). Otherwise the arm brakes along its current path — whose stopping
point was checked one cycle earlier — and the hold says why. Inside a plane's slow-down band
the speed caps shrink in proportion to the distance left.

The gripper's command is checked with the arm's: opening fingers swing out and down. Where the
arm's move is safe with the gripper as it is and only the gripper's change is not, the change is
held and the arm goes on (`gripper_held` says why). Held together, an arm at the table whose
operator has opened the hand could never leave it: every step upwards was refused for the
fingers' opening, and the arm stood engaged and still (seen with the T42 after a low release).
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.motion.fastmath import clip
from telesim_gui.core.motion.joint_limiter import JointLimiter
from telesim_gui.core.twin.collision import CollisionModel

MIN_SLOW_SCALE = 0.1  # inside a band the arm still creeps along, it does not freeze


class SafetyFilter:
    def __init__(self, limiter: JointLimiter, collision: CollisionModel):
        self.limiter = limiter
        self.collision = collision
        self.proximity_scale = 1.0
        self.blocked = 0
        self.gripper_held = ""  # why the last step kept the gripper where it was ("": it did not)

    def step(self, q, v, q_target, gripper_command=None, gripper_now=None) -> tuple[np.ndarray, np.ndarray, str]:
        """`gripper_now`: the gripper's last released command, kept if only the new one is unsafe."""
        q_c, v_c = self.limiter.step(q, v, q_target, self.proximity_scale)
        # Joint limits need no look-ahead here: every joint's speed is already bounded by what
        # it can brake before its limit (the limiter), and braking clamps each joint there too.
        q_stop = clip(self.limiter.stop_point(q_c, v_c), self.limiter.lower, self.limiter.upper)
        verdict = self.collision.check(q_stop, gripper_command)
        self.gripper_held = ""
        if not verdict.safe and gripper_now is not None and gripper_now != gripper_command:
            kept = self.collision.check(q_stop, gripper_now)
            if kept.safe:
                self.gripper_held = f"gripper held: {verdict.reason}"
                verdict = kept
        if verdict.safe:
            d = float(verdict.plane_distance)  # clipped as np.clip would (a NaN stays NaN)
            self.proximity_scale = MIN_SLOW_SCALE if d < MIN_SLOW_SCALE else (1.0 if d > 1.0 else d)
            return q_c, v_c, ""
        reason = verdict.reason
        self.blocked += 1
        q_b, v_b = self.limiter.brake(q, v)
        return q_b, v_b, reason

    def settle(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Decelerate to a hold (disengaged, watchdog, E-stop): the same braking, no target."""
        return self.limiter.brake(q, v)
