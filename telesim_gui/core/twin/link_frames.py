"""The robot's link frames in plain floats, from its URDF: forward kinematics without PyBullet.

The 500 Hz loop needs the arm's frames twice a cycle (the IK's Jacobian at its solution, the
collision check's TCP and link boxes at the stopping point). Asked of PyBullet, each costs a joint
reset (its forward kinematics over every link, 10–25 µs) and a getLinkStates call, and the frames
come back rounded: PyBullet holds them in doubles, but getLinkState reports orientations off by
up to 5e-7 and positions by ~1e-8 (measured on both robots). Worked out here from the URDF's
joint chain as PyBullet loads it — the root link's frame at the profile's base pose, then per
joint its fixed origin and one rotation (or slide) — they are PyBullet's own doubles to ~1e-15:
its calculateJacobian, which works on them, agrees (tests/twin/test_link_frames.py).

A frame is one tuple of 12 floats: the rotation's rows, then the origin. Fixed joints are folded
into the transforms around them (cached), and each movable joint's frame is kept turned so that
its axis is its z, which makes a rotation about it a mix of two columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from telesim_gui.core.model.urdf import UrdfModel, parse_urdf
from telesim_gui.core.twin.bullet import p

Frame = tuple[float, float, float, float, float, float, float, float, float, float, float, float]
IDENTITY: Frame = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
KNOWN_TYPES = ("fixed", "revolute", "continuous", "prismatic")


def compose(a: Frame, b: Frame) -> Frame:
    """a · b: the frame b, given in frame a, in a's parent."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22, ax, ay, az = a
    b00, b01, b02, b10, b11, b12, b20, b21, b22, bx, by, bz = b
    return (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21, a00 * b02 + a01 * b12 + a02 * b22,
            a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21, a10 * b02 + a11 * b12 + a12 * b22,
            a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21, a20 * b02 + a21 * b12 + a22 * b22,
            ax + a00 * bx + a01 * by + a02 * bz, ay + a10 * bx + a11 * by + a12 * bz, az + a20 * bx + a21 * by + a22 * bz)


def inverse(f: Frame) -> Frame:
    r00, r01, r02, r10, r11, r12, r20, r21, r22, x, y, z = f
    return (r00, r10, r20, r01, r11, r21, r02, r12, r22,
            -(r00 * x + r10 * y + r20 * z), -(r01 * x + r11 * y + r21 * z), -(r02 * x + r12 * y + r22 * z))


def from_origin(xyz, rpy) -> Frame:
    """A URDF <origin>: fixed-axis roll about x, then pitch about y, then yaw about z."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr, float(xyz[0]), float(xyz[1]), float(xyz[2]))


def from_pose(position, quaternion) -> Frame:
    x, y, z, w = (float(v) for v in quaternion)
    return (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
            float(position[0]), float(position[1]), float(position[2]))


def axis_turn(axis) -> Frame:
    """A rotation taking z onto the unit `axis` (exact 0s and 1s for an axis along x, y or z)."""
    n = math.sqrt(sum(float(v) * float(v) for v in axis))
    ax, ay, az = (float(v) / n for v in axis)
    # A first column perpendicular to the axis: x × axis, or y × axis when the axis is near x.
    ux, uy, uz = (0.0, -az, ay) if abs(ax) < 0.9 else (az, 0.0, -ax)
    m = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / m, uy / m, uz / m
    vx, vy, vz = ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux  # axis × u: right-handed
    return (ux, vx, ax, uy, vy, ay, uz, vz, az, 0.0, 0.0, 0.0)


def quaternion(f: Frame) -> tuple[float, float, float, float]:
    """The rotation as (x, y, z, w), by the same branches as Bullet's btMatrix3x3::getRotation
    (so the sign is the one PyBullet reports)."""
    m = ((f[0], f[1], f[2]), (f[3], f[4], f[5]), (f[6], f[7], f[8]))
    trace = m[0][0] + m[1][1] + m[2][2]
    out = [0.0, 0.0, 0.0, 0.0]
    if trace > 0.0:
        s = math.sqrt(trace + 1.0)
        out[3] = s * 0.5
        s = 0.5 / s
        out[0], out[1], out[2] = (m[2][1] - m[1][2]) * s, (m[0][2] - m[2][0]) * s, (m[1][0] - m[0][1]) * s
    else:
        i = (2 if m[1][1] < m[2][2] else 1) if m[0][0] < m[1][1] else (2 if m[0][0] < m[2][2] else 0)
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(m[i][i] - m[j][j] - m[k][k] + 1.0)
        out[i] = s * 0.5
        s = 0.5 / s
        out[3], out[j], out[k] = (m[k][j] - m[j][k]) * s, (m[j][i] + m[i][j]) * s, (m[k][i] + m[i][k]) * s
    return out[0], out[1], out[2], out[3]


@dataclass(frozen=True)
class Slot:
    """One movable joint's frame (axis along z): its parent slot's frame · `fixed` · the motion."""

    joint: int  # PyBullet index
    parent: int  # slot index (0: the root link)
    fixed: Frame
    revolute: bool  # else prismatic
    source: tuple[int, int]  # where its value comes from: (ARM, k), (GRIPPER, k) or (HELD, k)


ARM, GRIPPER, HELD = 0, 1, 2


class KinematicTree:
    """Every link's frame as (slot, offset): the nearest movable joint above it, and the fixed
    transform from that joint's (turned) frame to the link's own URDF frame (None: the same)."""

    def __init__(self, world, model: UrdfModel | None = None):
        model = model or parse_urdf(world.urdf_path)
        base = world.profile.model.base
        arm = {name: k for k, name in enumerate(world.profile.arm.joint_names)}
        gripper = {j.name: k for k, j in enumerate(world.profile.gripper.joints)}
        self.slots: list[Slot | None] = [None]  # slot 0 is the root link, at the base pose
        self.root: Frame = from_origin(base.xyz, base.rpy)
        self.held_joints: list[int] = []  # PyBullet indices of movable joints neither arm nor gripper
        self.link: dict[int, tuple[int, Frame | None]] = {-1: (0, None)}  # PyBullet link → (slot, offset)
        children: dict[str, list] = {}
        for joint in model.joints.values():
            if joint.type not in KNOWN_TYPES:
                raise ValueError(f"joint '{joint.name}' is {joint.type}: not worked out in floats")
            children.setdefault(joint.parent, []).append(joint)
        # Down the tree from the root: (link name, slot, offset of that link in the slot's frame).
        stack = [(model.root_link, 0, IDENTITY)]
        while stack:
            link_name, slot, offset = stack.pop()
            for joint in children.get(link_name, []):
                index = world.joint_index[joint.name]
                at_zero = compose(offset, from_origin(joint.xyz, joint.rpy))
                if joint.type == "fixed":
                    self.link[index] = (slot, at_zero)
                    stack.append((joint.child, slot, at_zero))
                    continue
                turn = axis_turn(joint.axis)
                source = ((ARM, arm[joint.name]) if joint.name in arm else
                          (GRIPPER, gripper[joint.name]) if joint.name in gripper else (HELD, len(self.held_joints)))
                if source[0] == HELD:
                    self.held_joints.append(index)
                self.slots.append(Slot(index, slot, compose(at_zero, turn), joint.type != "prismatic", source))
                unturn = inverse(turn)
                self.link[index] = (len(self.slots) - 1, None if unturn == IDENTITY else unturn)
                stack.append((joint.child, len(self.slots) - 1, unturn))
        self.order = sorted(range(1, len(self.slots)), key=self._depth)

    def _depth(self, slot: int) -> int:
        depth = 0
        while slot:
            slot = self.slots[slot].parent
            depth += 1
        return depth

    def ancestors(self, slots) -> list[int]:
        """The slots these depend on (themselves included), parents first."""
        need = set()
        for slot in slots:
            while slot and slot not in need:
                need.add(slot)
                slot = self.slots[slot].parent
        return [s for s in self.order if s in need]


class LinkFrames:
    """Frames of chosen links as functions of the arm's and the gripper's joint values.

    Joints neither arm nor gripper (Baxter's idle arm and head) keep the values PyBullet had when
    this was built, or at the last `refresh()`."""

    def __init__(self, world, links, tree: KinematicTree | None = None):
        self.tree = tree = tree or KinematicTree(world)
        self.world = world
        self.links = list(links)
        needed = tree.ancestors(tree.link[link][0] for link in self.links)
        groups = {tree.slots[s].source[0] for s in needed}
        self.moved_by_gripper = GRIPPER in groups
        self._arm_only = groups <= {ARM}
        # Where each step's value is in arm values + gripper values + held values.
        self._arms, self._grips = len(world.profile.arm.joints), len(world.profile.gripper.joints)
        first = {ARM: 0, GRIPPER: self._arms, HELD: self._arms + self._grips}
        self._steps = [(s, tree.slots[s].parent, tree.slots[s].fixed, tree.slots[s].revolute,
                        first[tree.slots[s].source[0]] + tree.slots[s].source[1]) for s in needed]
        self.refresh()

    def refresh(self) -> bool:
        """Read the held joints' values from PyBullet again (someone else set them); True if
        any of them changed."""
        held = self.tree.held_joints
        states = p.getJointStates(self.world.robot, held, physicsClientId=self.world.cid) if held else []
        before, self.held = getattr(self, "held", None), [float(s[0]) for s in states]
        return self.held != before

    def slots(self, arm_q, gripper=(), frames: list | None = None) -> list:
        """Every needed slot's frame (None for slots not needed), for the arm's joint values
        `arm_q` (floats) and the gripper's joint values (as TwinWorld sets them for a command).
        `frames`: slots already worked out for the same values (by any LinkFrames of the same
        tree), completed in place."""
        if self._arm_only:
            values = arm_q
        else:
            if self.moved_by_gripper and len(gripper) != self._grips:
                raise ValueError(f"{len(gripper)} gripper joint values for {self._grips} gripper joints")
            values = [*arm_q, *(gripper or [0.0] * self._grips), *self.held]
        if frames is None:
            frames = [None] * len(self.tree.slots)
            frames[0] = self.tree.root
            steps = self._steps
        else:
            steps = [step for step in self._steps if frames[step[0]] is None]
        cos, sin = math.cos, math.sin
        for s, parent, fixed, revolute, k in steps:
            a00, a01, a02, a10, a11, a12, a20, a21, a22, ax, ay, az = frames[parent]
            f00, f01, f02, f10, f11, f12, f20, f21, f22, fx, fy, fz = fixed
            m00, m01, m02 = a00 * f00 + a01 * f10 + a02 * f20, a00 * f01 + a01 * f11 + a02 * f21, a00 * f02 + a01 * f12 + a02 * f22
            m10, m11, m12 = a10 * f00 + a11 * f10 + a12 * f20, a10 * f01 + a11 * f11 + a12 * f21, a10 * f02 + a11 * f12 + a12 * f22
            m20, m21, m22 = a20 * f00 + a21 * f10 + a22 * f20, a20 * f01 + a21 * f11 + a22 * f21, a20 * f02 + a21 * f12 + a22 * f22
            x, y, z = ax + a00 * fx + a01 * fy + a02 * fz, ay + a10 * fx + a11 * fy + a12 * fz, az + a20 * fx + a21 * fy + a22 * fz
            v = values[k]
            if revolute:  # · Rz(v): the first two columns turn into each other
                c, sn = cos(v), sin(v)
                frames[s] = (c * m00 + sn * m01, c * m01 - sn * m00, m02, c * m10 + sn * m11, c * m11 - sn * m10, m12,
                             c * m20 + sn * m21, c * m21 - sn * m20, m22, x, y, z)
            else:  # a slide along z
                frames[s] = (m00, m01, m02, m10, m11, m12, m20, m21, m22, x + v * m02, y + v * m12, z + v * m22)
        return frames

    def link_frame(self, frames, link: int) -> Frame:
        """A link's own (URDF) frame from slots(): what PyBullet's getLinkState()[4:6] gives."""
        slot, offset = self.tree.link[link]
        return frames[slot] if offset is None else compose(frames[slot], offset)
