"""Grasping in the twin: a cube the closing fingers pinch from both sides moves with the hand,
until the gripper opens or the grip is too weak for it and it slips.

Friction grasps between position-driven fingers and a 30 g cube are not reliable in PyBullet
(the cube squirts out or jitters as the fingers press into it), and the study needs towers built
in the twin. So the physics decides only *whether* the cube is held: every finger touches it while
the gripper is closing. From then on the cube is carried at the pose it had in the hand until the
gripper opens again or the cube slips; let go either way, it leaves with the hand's velocity and
falls, slides and stacks under physics. This is the twin's model of a grasp, not a simulation of
finger contact.

How a grasp slips (the profile's `gripper.slip`; false carries the cube rigidly, as before). Two
fingers squeezing a cube with F_grip hold it by friction on two faces, at most F_hold = 2 μ F_grip
along them. They must hold its weight and what accelerating it takes, m·g + m·|a|, with a safety
factor SF for what the model leaves out (compliant fingers roll), and, for a pinch off the cube's
centre, the twist of that load about the finger axis, which the pads resist only up to
F_hold·r_pad (grasp_slip.py has the limit ellipse). The cube slips the first physics step that

    SF · √(f² + (τ / r_pad)²)  >  2 μ F_grip,   f = m (g + |a|),   τ = m |(a + g ẑ) · w|,
    F_grip = grip_force_n × squeeze_pct(force limit) / 100 × squeeze_share(command, contact)

- w: the pinch's lever, u × r (u the finger axis, between the two faces' contact normals; r from
  the hand's centre line at the fingertips' depth to the cube's centre: `finger_axis_pinch`),
  measured at the take and carried in the TCP frame; its length is `pinch_offset_m`. r_pad is
  `grip_pad_radius_m` (none: the twist is not modelled).
- F_grip: the gripper's squeeze at 100 % (`grip_force_n`) times the share the force limit lets it
  press with (`Gripper.squeeze_pct`: the limit; Baxter's, the lower of it and the holding force).
  The limit is the command's `gripper.force_limit_pct`, which whoever feeds the twin copies into
  `GraspAssist.force_limit_pct`; the profile's until then. μ is `grip_friction`, SF
  `grip_safety_factor`.
- squeeze_share: 1 for a force-controlled gripper (`gripper.squeeze: force`, the default: Baxter's
  presses with its set force wherever its position goal is). A position-controlled one (`squeeze:
  position`, the T42: servos winding tendons through compliant flexures) squeezes only as far as
  the live command lies past the contact, min(1, (command ratio − pinch_ratio) / squeeze_full_past),
  so a hand closed part of the way grips weaker and opening a little loosens it. Its squeeze builds
  while the fingers close on a cube still resting where it was taken, whose weight that support
  bears: such a grip is judged from when the hand has lifted the cube LIFTED_OFF_M off its place.
  A cube it loses while the command has opened (OPENED below its closest since the take) is let go
  as by the opening, earlier than the fingers clear it, and not counted as a slip: the person
  released it; `slips` counts grips that lost a cube squeezing as hard as they were told to.
- a: the acceleration of the hand where it holds the cube (the cube's centre carried in the TCP
  frame, so a turning wrist counts), the second derivative of the least-squares parabola through
  its last ACCEL_WINDOW_S of positions. Raw finite differences would ring: the physics steps at
  240 Hz on the latest of the pipeline's 500 Hz commands (measured on a scripted UR3 run: p99 of
  9 m/s² raw, 1.8 m/s² fitted), and steps that repeat a command after a stall are spread out
  (`HandAcceleration`). Until the window has filled after a take, only the weight counts.
- |a| is added to g whatever its direction in f: the model does not know how the finger faces meet
  the load, so it takes the worst case. The twist uses the acceleration as it is: the lever is known.
- A slip is a release: the cube leaves with the hand's velocity, as from an opening, and is
  counted (`slips`); the detector judges it as any release in the air (a drop unless it lands on
  the tower). Fingers still closing do not take it again, not until the gripper has opened or
  the cube has left the hand's reach.
- Deterministic: nothing random, so the same commands slip the cube at the same step.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.task.grasp_slip import (
    ACCEL_WINDOW_S,
    GRAVITY,
    LIFTED_OFF_M,
    HandAcceleration,
    finger_axis_pinch,
    grip_margin,
    pinch_lever,
)
from telesim_gui.core.twin.bullet import p

__all__ = ["ACCEL_WINDOW_S", "CONTACT_M", "GRAVITY", "GraspAssist", "HandAcceleration", "MIN_CLOSING",
           "RELEASE_OPENING"]

CONTACT_M = 0.003  # a finger this close to a cube touches it
MIN_CLOSING = 0.03  # of the gripper's span: an open gripper never holds
RELEASE_OPENING = 0.04  # of the span: opening this much past the pinch lets go
OPPOSED_COS = -0.5  # the two fingers' contact normals at more than 120° apart
SWEEP_STEP = 0.05  # of the span: a fast closing is checked this finely
OPENED = 0.01  # of the span: a position squeeze lost this far below its closest is a release, not a slip


class GraspAssist:
    def __init__(self, physics):
        self.physics = physics
        self.cid = physics.cid
        g = physics.profile.gripper
        self._min, self._span = g.command_min, g.command_max - g.command_min
        self.held: str | None = None
        self.pinch_ratio = 0.0  # the gripper's closing ratio when the cube was taken
        self.pinch_offset_m = 0.0  # how far the held cube's centre is from the finger axis (grasp_slip.py)
        self.pinch_depth_m = 0.0  # how far down the approach from the TCP the fingers pinched it
        self._lever = np.zeros(3)  # the pinch's lever u × r, in the TCP frame
        self._rel: tuple[np.ndarray, np.ndarray] | None = None  # cube in the TCP frame
        self._last_ratio = 0.0
        self._last_pose: np.ndarray | None = None
        self._velocity = np.zeros(3)
        self._separating: set[str] = set()  # released cubes the hand still overlaps
        self.grasps = 0
        self._tcp_index = physics.kin.link_index[physics.profile.arm.tcp_link]
        # The slip model (the module's docstring): the force limit is the command's, set by the owner.
        self.slip = bool(g.slip)
        self.force_limit_pct = float(g.force_limit_pct)
        self.slips = 0
        self.margin = float("inf")  # F_hold over the load, at the last step held (< 1 slips; inf: not judged)
        self.accel = 0.0  # the hand's fitted acceleration at the cube, at the last step held (m/s²)
        self._slipped: set[str] = set()  # slipped, and neither has the gripper opened nor the cube left the hand
        self._accel = HandAcceleration(max(int(round(ACCEL_WINDOW_S * physics.rate)), 3), physics.rate)
        self._position_squeeze = g.squeeze == "position"
        self._lifted = False  # the held cube has left its place (a position squeeze is judged from then)
        self._taken_z = 0.0  # the held cube's height at the take
        self._closed_to = 0.0  # the command's highest closing ratio since the take

    @property
    def separating(self) -> bool:
        """A released cube still overlaps the hand (collisions with it not yet back on)."""
        return bool(self._separating)

    def _ratio(self, command: float) -> float:
        return min(max((command - self._min) / self._span, 0.0), 1.0) if self._span else 0.0

    def _tcp(self):
        """The TCP link's frame (position, quaternion) in the kinematic world, as tuples."""
        state = p.getLinkState(self.physics.kin.robot, self._tcp_index, physicsClientId=self.physics.kin.cid)
        return state[4], state[5]

    def update(self, gripper_command: float) -> None:
        """Once per physics step, after the hand has moved and before the world steps."""
        ratio = self._ratio(gripper_command)
        # Only fingers that are closing can take a cube: a shut gripper lowered onto one cannot.
        previous = self._last_ratio
        closing = ratio > previous + 1e-9
        self._last_ratio = ratio
        if ratio < previous - 1e-9:
            self._slipped.clear()  # opening: the next closing may take them again
        self._finish_separating()
        if self._slipped:
            self._forget_gone()
        if self.held is not None:
            if ratio < self.pinch_ratio - RELEASE_OPENING:
                self.let_go()
                return
            carried_at, tcp_q = self._carry()
            self._closed_to = max(self._closed_to, ratio)
            if self.slip and self._slipping(carried_at, tcp_q):
                if self._position_squeeze and ratio < self._closed_to - OPENED:
                    self.let_go()  # the person opening: the squeeze gone before the fingers clear the cube
                    return
                self.slips += 1
                self._slipped.add(self.held)
                self.let_go()  # with the velocity _carry gave it: as an opening would
            return
        if ratio >= MIN_CLOSING and closing:
            self._close_from(previous, ratio)

    def _close_from(self, previous: float, ratio: float) -> None:
        """Did the fingers meet a cube on their way from `previous` to `ratio`? A trigger or a key
        shuts the gripper within a step or two: the fingers of a fully shut T42 curl past a 5 cm
        cube, so the closing in between is swept (in SWEEP_STEP steps) as the real fingers would."""
        hand, q = self.physics.hand, self.physics.arm_q
        n = max(int(np.ceil((ratio - previous) / SWEEP_STEP)), 1)
        for i in range(1, n + 1):
            r = previous + (ratio - previous) * i / n
            if i < n:
                hand.follow(q, self._min + r * self._span)
            pinched = self._pinched()
            if pinched is not None:
                self._take(*pinched, r)
                break
        if i < n:
            hand.follow(q, self._min + ratio * self._span)  # where the fingers are commanded to be

    # --- taking and carrying -----------------------------------------------------------------
    def _pinched(self) -> tuple[str, np.ndarray] | None:
        """The cube the fingers pinch, with where each finger touches it."""
        hand = self.physics.hand
        fingers = hand.fingers
        if len(fingers) < 2:
            return None  # one finger (or none) cannot pinch
        tcp_p = np.array(self._tcp()[0])
        reach = self._reach()
        for name, body in self.physics.cubes.items():
            pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
            if np.linalg.norm(np.array(pos) - tcp_p) > reach or name in self._slipped:
                continue  # far from the hand (skip the contact queries), or slipping out of it
            contacts = self._pinches(body, fingers)
            if contacts is not None:
                return name, contacts
        return None

    def _pinches(self, body: int, fingers) -> np.ndarray | None:
        """Every finger touches the cube, and from opposite sides: the contact normals of the first
        two fingers point against each other (fingertips closing on the top face touch it too,
        but both from above, and hold nothing). Returns each finger's mean contact point on the
        cube and its contact normal, rows [point 0, point 1, …, normal 0, normal 1, …] (None: no pinch)."""
        hand = self.physics.hand
        normals, touches = [], []
        for finger in fingers:
            points = [c for part in hand.finger_bodies(finger)
                      for c in p.getClosestPoints(part, body, CONTACT_M, physicsClientId=self.cid)]
            if not points:
                return None
            n = np.sum([c[7] for c in points], axis=0)
            normals.append(n / max(np.linalg.norm(n), 1e-12))
            touches.append(np.mean([c[6] for c in points], axis=0))
        return np.array(touches + normals) if float(np.dot(normals[0], normals[1])) < OPPOSED_COS else None

    def _take(self, name: str, contacts: np.ndarray, ratio: float) -> None:
        body = self.physics.cubes[name]
        tcp_p, tcp_q = self._tcp()
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
        inv_p, inv_q = p.invertTransform(tcp_p, tcp_q)
        self._rel = p.multiplyTransforms(inv_p, inv_q, pos, orn)
        self.held, self.pinch_ratio = name, ratio
        k = len(contacts) // 2
        approach = p.multiplyTransforms((0, 0, 0), tcp_q, (0, 0, 1), (0, 0, 0, 1))[0]  # the TCP's z
        axis, at = finger_axis_pinch(tcp_p, approach, contacts[:k], contacts[k:])
        self.pinch_depth_m = float(np.dot(np.subtract(at, tcp_p), approach))
        lever = pinch_lever(axis, at, pos)  # fixed in the hand while held: the cube rides rigidly
        self._lever = np.array(p.multiplyTransforms((0, 0, 0), inv_q, lever.tolist(), (0, 0, 0, 1))[0])
        self.pinch_offset_m = float(np.linalg.norm(lever))
        self._last_pose = np.array(pos)
        self._set_hand_collisions(body, False)  # the closing fingers would squeeze it out
        self.grasps += 1
        self._accel.reset()
        self.margin, self.accel = float("inf"), 0.0
        self._lifted, self._taken_z, self._closed_to = not self._position_squeeze, float(pos[2]), ratio

    def _carry(self) -> tuple[np.ndarray, tuple]:
        """Move the held cube with the hand; returns where its centre went, and the hand's turn."""
        body = self.physics.cubes[self.held]
        # The hand's frames come from the kinematic world, which follow() updated this step.
        tcp_p, tcp_q = self._tcp()
        pos, orn = p.multiplyTransforms(tcp_p, tcp_q, *self._rel)
        pos_a = np.array(pos)
        self._velocity = (pos_a - self._last_pose) * self.physics.rate if self._last_pose is not None else np.zeros(3)
        self._last_pose = pos_a
        p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.cid)
        p.resetBaseVelocity(body, self._velocity.tolist(), (0, 0, 0), physicsClientId=self.cid)
        return pos_a, tcp_q

    # --- slipping --------------------------------------------------------------------------------
    def holding_force(self) -> float:
        """F_hold = 2 μ F_grip (N): what the pinch holds along the fingers' faces, at the force limit
        and, for a position squeeze, as far as the live command lies past the contact (nothing held:
        as a full close would)."""
        g = self.physics.profile.gripper
        share = g.squeeze_share(self._last_ratio, self.pinch_ratio) if self.held is not None else 1.0
        return 2.0 * g.grip_friction * g.grip_force_n * g.squeeze_pct(self.force_limit_pct) / 100.0 * share

    def _slipping(self, cube_at: np.ndarray, tcp_q) -> bool:
        """Is the load, with the safety factor and an off-centre pinch's twist, outside what the
        pinch holds this step (grasp_slip.py)?"""
        g = self.physics.profile.gripper
        self._accel.push(cube_at)
        accel = self._accel.value()
        self.accel = float(np.linalg.norm(accel))
        if not self._lifted:  # a position squeeze still building on a cube its support still bears
            self._lifted = bool(cube_at[2] > self._taken_z + LIFTED_OFF_M)
            if not self._lifted:
                self.margin = float("inf")
                return False
        lever = p.multiplyTransforms((0, 0, 0), tcp_q, self._lever.tolist(), (0, 0, 0, 1))[0]
        self.margin = grip_margin(self.holding_force(), g.grip_safety_factor, self.physics.profile.task.cube_mass,
                                  accel, lever, g.grip_pad_radius_m)
        return self.margin < 1.0

    def _forget_gone(self) -> None:
        """A slipped cube that has left the hand's reach (fallen away, or put back) may be taken again."""
        tcp_p, reach = np.array(self._tcp()[0]), self._reach()
        for name in list(self._slipped):
            pos, _ = p.getBasePositionAndOrientation(self.physics.cubes[name], physicsClientId=self.cid)
            if np.linalg.norm(np.array(pos) - tcp_p) > reach:
                self._slipped.discard(name)

    def _reach(self) -> float:
        """Farther from the TCP than this (m), a cube's centre is out of the fingers' reach."""
        return self.physics.profile.task.cube_size * 1.5 + 0.05

    def let_go(self) -> None:
        if self.held is None:
            return
        body = self.physics.cubes[self.held]
        p.resetBaseVelocity(body, self._velocity.tolist(), (0, 0, 0), physicsClientId=self.cid)
        self._separating.add(self.held)
        self.held, self._rel, self._last_pose = None, None, None

    # --- collisions with the hand ------------------------------------------------------------------
    def _set_hand_collisions(self, body: int, on: bool) -> None:
        for part in self.physics.hand.bodies():
            p.setCollisionFilterPair(part, body, -1, -1, int(on), physicsClientId=self.cid)

    def _finish_separating(self) -> None:
        """A released cube collides with the hand again once nothing of the hand overlaps it."""
        for name in list(self._separating):
            body = self.physics.cubes[name]
            if not any(p.getClosestPoints(part, body, 0.0, physicsClientId=self.cid)
                       for part in self.physics.hand.bodies()):
                self._set_hand_collisions(body, True)
                self._separating.discard(name)
