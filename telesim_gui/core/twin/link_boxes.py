"""A box around each of the robot's links, and lower bounds on the distances the collision check
asks PyBullet for.

A distance query costs PyBullet 5–25 µs, and the first of a cycle a joint reset (10–25 µs) too.
The check only needs to know, of each distance it would ask, whether it is more than the item's
recheck distance (its margin, or a plane's slow band: collision.py). A lower bound above that
answers it without PyBullet, and the item is asked again once the bound, shrunk by the travel
since, could be inside it — the same rule as for a measured distance.

Why the verdict cannot change (the check is in tests/twin/test_collision_culling.py): a bound is
at most the distance PyBullet would measure (below), so an item it passes is more than its recheck
distance ≥ its margin away, and was never the reason for a hold; nor does it count for the slow
band, which reads only the items measured inside their band (a bound above the band says the item
is not). The items inside their margin or band are measured every cycle, as before, by PyBullet
on the same joint positions.

Why a bound is at most the measured distance. Bullet keeps, per link, a box in the link's
inertial frame that holds its collision shape with the margin around it, and reports the link's
world AABB as that box turned into the world; the box is recovered here from sampled AABBs (and
checked to give every one of them back), or, if a link's AABB is made some other way, the box
taken is one every sampled AABB contains it in (so it holds the shape too). A link no joint of
the arm or gripper moves keeps its world AABB. The distance between two sets is at least that
between any two sets containing them: between two boxes it is at least their gap along any one
direction (projecting shortens no distance), and at least the gap between their world AABBs; a
link's box is fully on the free side of a plane by its centre's height less its reach along the
normal. CULL_PAD is taken off every bound: the link frames here agree with PyBullet's to ~1e-15,
but its distance query against a slab metres wide is only good to ~0.1 mm.
"""

from __future__ import annotations

import math

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.link_frames import IDENTITY, compose, from_pose

CULL_PAD = 0.001  # m taken off every bound (10× PyBullet's slab query error)
BOX_PAD = 1e-6  # m added to every box side: the sampled AABBs' round-off
QUARTERS = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi])


def sample_configurations(lower, upper, count: int, seed: int) -> list[np.ndarray]:
    """Random arm configurations, half of them with each joint on a quarter turn where the limits
    allow: URDF frames are mostly square to the world at such angles, and a box sampled with its
    link square to the world is tight."""
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    out = []
    for k in range(count):
        q = rng.uniform(lower, upper)
        if k % 2:
            quarter = rng.choice(QUARTERS, size=q.shape)
            q = np.where((quarter >= lower) & (quarter <= upper), quarter, q)
        out.append(q)
    return out


class LinkBoxes:
    """`box(link, slots)`: (centre, axes, half sides) in the world, the axes as a rotation's rows.

    For a link the arm or gripper moves, Bullet's own box around its shape, in the link's
    inertial frame (recovered from sampled AABBs, below); for the others, the world AABB at their
    (held) joint values, read again by `refresh()`."""

    def __init__(self, world, frames, moving: set[int], links, *, samples: int = 40, seed: int = 17):
        self.world, self.frames = world, frames
        self.moving = [link for link in links if link in moving]
        self.still = [link for link in links if link not in moving]
        self.local: dict[int, tuple] = {}  # link → (slot, box's centred frame in the slot's, half sides)
        self.recovered: set[int] = set()  # links whose box is Bullet's own (else a looser sampled one)
        self.centre: dict[int, tuple] = {}  # link → its box's centre in its inertial frame
        self._sample(samples, seed)
        self.fixed: dict[int, tuple] = {}
        self.refresh()

    def refresh(self) -> None:
        robot, cid = self.world.robot, self.world.cid
        self.fixed = {link: aabb_box(*p.getAABB(robot, link, physicsClientId=cid)) for link in self.still}

    def _sample(self, samples: int, seed: int) -> None:
        """Bullet keeps a box around each link's shape (margin included) in the link's inertial
        frame, and reports its world AABB as that box turned into the world: half sides |R|·h
        about the turned centre. So the box is recovered from sampled AABBs by least squares,
        and kept if it gives every sampled AABB back to 1e-9; else (a shape Bullet bounds some
        other way) the box taken is, per axis, the tightest side of the sampled AABBs seen from
        that frame, which contains the shape too (each of them does)."""
        world, frames, tree = self.world, self.frames, self.frames.tree
        robot, cid = world.robot, world.cid
        g = world.profile.gripper
        offsets = {}
        for link in self.moving:
            slot, offset = tree.link[link]
            inertial = p.getDynamicsInfo(robot, link, physicsClientId=cid)[3:5]
            offsets[link] = (slot, compose(offset or IDENTITY, from_pose(*inertial)))
        seen = {link: [] for link in self.moving}
        rng = np.random.default_rng(seed + 1)
        before, before_grip = world.arm_positions(), world.gripper_command
        lower = [j.lower for j in world.profile.arm.joints]
        upper = [j.upper for j in world.profile.arm.joints]
        for q in sample_configurations(lower, upper, samples, seed):
            command = float(rng.uniform(g.command_min, g.command_max)) if g.joints else 0.0
            world.set_arm_and_gripper(q, command) if g.joints else world.set_arm(q)
            slots = frames.slots(q.tolist(), [v[0] for v in world._gripper_values(command)] if g.joints else ())
            for link, (slot, offset) in offsets.items():
                f = compose(slots[slot], offset)
                a, b = (np.array(v) for v in p.getAABB(robot, link, physicsClientId=cid))
                seen[link].append((np.array(f[:9]).reshape(3, 3), np.array(f[9:]), a, b))
        world.set_arm(before)
        if g.joints:
            world.set_gripper(g.command_min if before_grip is None else before_grip)
        for link, rows in seen.items():
            cx, cy, cz, *half = self._fit(link, rows)
            slot, offset = offsets[link]
            self.local[link] = (slot, compose(offset, (*IDENTITY[:9], cx, cy, cz)), tuple(half))
            self.centre[link] = (cx, cy, cz)

    def _fit(self, link: int, rows) -> tuple:
        """(centre x, y, z, half x, y, z) in the inertial frame, from (R, t, AABB lo, hi) rows."""
        turned = np.vstack([np.abs(r) for r, _, _, _ in rows])
        halves = np.concatenate([(b - a) / 2 for _, _, a, b in rows])
        centres = np.array([r.T @ ((a + b) / 2 - t) for r, t, a, b in rows])
        half = np.linalg.lstsq(turned, halves, rcond=None)[0]
        centre = centres.mean(axis=0)
        if (np.abs(turned @ half - halves).max() < 1e-9 and np.ptp(centres, axis=0).max() < 1e-9
                and (half >= 0).all()):
            self.recovered.add(link)
        else:
            high = np.min([c + np.abs(r.T) @ ((b - a) / 2) for (r, _, a, b), c in zip(rows, centres, strict=True)], axis=0)
            low = np.max([c - np.abs(r.T) @ ((b - a) / 2) for (r, _, a, b), c in zip(rows, centres, strict=True)], axis=0)
            centre, half = (high + low) / 2, (high - low) / 2
        return (*centre.tolist(), *(half + BOX_PAD).tolist())

    def box(self, link: int, slots) -> tuple:
        """The link's box in the world: its rotation's rows, its centre, its half sides (15 floats)."""
        box = self.fixed.get(link)
        if box is not None:
            return box
        slot, centred, half = self.local[link]
        return compose(slots[slot], centred) + half


def aabb_box(lo, hi) -> tuple:
    """A world AABB as a box (the world's axes), its sides padded."""
    return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, *((a + b) / 2 for a, b in zip(lo, hi, strict=True)),
            *((b - a) / 2 + BOX_PAD for a, b in zip(lo, hi, strict=True)))


def plane_gap(box, nx: float, ny: float, nz: float, offset: float) -> float:
    """At most the distance from the box to the half-space n·x ≤ offset (its slab lies inside it):
    the centre's height above the plane less the box's reach along the normal."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, cx, cy, cz, hx, hy, hz = box
    reach = (hx * abs(nx * r00 + ny * r10 + nz * r20) + hy * abs(nx * r01 + ny * r11 + nz * r21)
             + hz * abs(nx * r02 + ny * r12 + nz * r22))
    return nx * cx + ny * cy + nz * cz - offset - reach - CULL_PAD


def aabb_gap(box, other) -> float:
    """At most the distance between two boxes: the gap between the world AABBs around them."""
    ax, ay, az, ex, ey, ez = _aabb(box)
    bx, by, bz, fx, fy, fz = _aabb(other)
    gx = max(abs(bx - ax) - ex - fx, 0.0)
    gy = max(abs(by - ay) - ey - fy, 0.0)
    gz = max(abs(bz - az) - ez - fz, 0.0)
    return math.sqrt(gx * gx + gy * gy + gz * gz) - CULL_PAD


def _aabb(box) -> tuple[float, float, float, float, float, float]:
    """The centre and half sides of the world AABB around a box."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, cx, cy, cz, hx, hy, hz = box
    return (cx, cy, cz, hx * abs(r00) + hy * abs(r01) + hz * abs(r02), hx * abs(r10) + hy * abs(r11) + hz * abs(r12),
            hx * abs(r20) + hy * abs(r21) + hz * abs(r22))


def line_gap(box, other) -> float:
    """At most the distance between two boxes: their gap along the line between their centres
    (each reaches along it by its half sides times its axes' share of the line)."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22, ax, ay, az, ahx, ahy, ahz = box
    b00, b01, b02, b10, b11, b12, b20, b21, b22, bx, by, bz, bhx, bhy, bhz = other
    dx, dy, dz = bx - ax, by - ay, bz - az
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if length < 1e-9:
        return -CULL_PAD
    dx, dy, dz = dx / length, dy / length, dz / length
    reach = (ahx * abs(dx * a00 + dy * a10 + dz * a20) + ahy * abs(dx * a01 + dy * a11 + dz * a21)
             + ahz * abs(dx * a02 + dy * a12 + dz * a22) + bhx * abs(dx * b00 + dy * b10 + dz * b20)
             + bhy * abs(dx * b01 + dy * b11 + dz * b21) + bhz * abs(dx * b02 + dy * b12 + dz * b22))
    return length - reach - CULL_PAD
