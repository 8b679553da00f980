"""Grasping in the twin: a cube the closing fingers pinch from both sides moves with the hand.

Friction grasps between position-driven fingers and a 30 g cube are not reliable in PyBullet
(the cube squirts out or jitters as the fingers press into it), and the study needs towers built
in the twin. So the physics decides only *whether* the cube is held: every finger touches it while
the gripper is closing. From then until the gripper opens again the cube is carried rigidly at the
pose it had in the hand; released, it leaves with the hand's velocity and falls, slides and
stacks under physics. This is the twin's model of a grasp, not a simulation of finger contact.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.bullet import p

CONTACT_M = 0.003  # a finger this close to a cube touches it
MIN_CLOSING = 0.03  # of the gripper's span: an open gripper never holds
RELEASE_OPENING = 0.04  # of the span: opening this much past the pinch lets go
OPPOSED_COS = -0.5  # the two fingers' contact normals at more than 120° apart
SWEEP_STEP = 0.05  # of the span: a fast closing is checked this finely


class GraspAssist:
    def __init__(self, physics):
        self.physics = physics
        self.cid = physics.cid
        g = physics.profile.gripper
        self._min, self._span = g.command_min, g.command_max - g.command_min
        self.held: str | None = None
        self.pinch_ratio = 0.0  # the gripper's closing ratio when the cube was taken
        self._rel: tuple[np.ndarray, np.ndarray] | None = None  # cube in the TCP frame
        self._last_ratio = 0.0
        self._last_pose: np.ndarray | None = None
        self._velocity = np.zeros(3)
        self._separating: set[str] = set()  # released cubes the hand still overlaps
        self.grasps = 0
        self._tcp_index = physics.kin.link_index[physics.profile.arm.tcp_link]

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
        self._finish_separating()
        if self.held is not None:
            if ratio < self.pinch_ratio - RELEASE_OPENING:
                self.let_go()
            else:
                self._carry()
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
            name = self._pinched()
            if name is not None:
                self._take(name, r)
                break
        if i < n:
            hand.follow(q, self._min + ratio * self._span)  # where the fingers are commanded to be

    # --- taking and carrying -----------------------------------------------------------------
    def _pinched(self) -> str | None:
        hand = self.physics.hand
        fingers = hand.fingers
        if len(fingers) < 2:
            return None  # one finger (or none) cannot pinch
        tcp_p = np.array(self._tcp()[0])
        reach = self.physics.profile.task.cube_size * 1.5 + 0.05
        for name, body in self.physics.cubes.items():
            pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
            if np.linalg.norm(np.array(pos) - tcp_p) > reach:
                continue  # far from the hand: skip the contact queries
            if self._pinches(body, fingers):
                return name
        return None

    def _pinches(self, body: int, fingers) -> bool:
        """Every finger touches the cube, and from opposite sides: the contact normals of the first
        two fingers point against each other (fingertips closing on the top face touch it too,
        but both from above, and hold nothing)."""
        hand = self.physics.hand
        normals = []
        for finger in fingers:
            points = [c for part in hand.finger_bodies(finger)
                      for c in p.getClosestPoints(part, body, CONTACT_M, physicsClientId=self.cid)]
            if not points:
                return False
            n = np.sum([c[7] for c in points], axis=0)
            normals.append(n / max(np.linalg.norm(n), 1e-12))
        return float(np.dot(normals[0], normals[1])) < OPPOSED_COS

    def _take(self, name: str, ratio: float) -> None:
        body = self.physics.cubes[name]
        tcp_p, tcp_q = self._tcp()
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
        inv_p, inv_q = p.invertTransform(tcp_p, tcp_q)
        self._rel = p.multiplyTransforms(inv_p, inv_q, pos, orn)
        self.held, self.pinch_ratio = name, ratio
        self._last_pose = np.array(pos)
        self._set_hand_collisions(body, False)  # the closing fingers would squeeze it out
        self.grasps += 1

    def _carry(self) -> None:
        body = self.physics.cubes[self.held]
        # The hand's frames come from the kinematic world, which follow() updated this step.
        tcp_p, tcp_q = self._tcp()
        pos, orn = p.multiplyTransforms(tcp_p, tcp_q, *self._rel)
        pos_a = np.array(pos)
        self._velocity = (pos_a - self._last_pose) * self.physics.rate if self._last_pose is not None else np.zeros(3)
        self._last_pose = pos_a
        p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.cid)
        p.resetBaseVelocity(body, self._velocity.tolist(), (0, 0, 0), physicsClientId=self.cid)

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
