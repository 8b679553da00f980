"""How far each link's shape reaches along any direction: its hull's vertices, or its box's corners.

A box bound (link_boxes.py) is loose for two links a centimetre apart: their boxes' corners stick
out past the shapes. Along a good direction — the one between the closest points when the pair
was last measured — the gap between the shapes' reaches is a much tighter lower bound on their
distance, and still a bound: the distance between two sets is at least their gap along any unit
direction (projecting shortens no distance).

A link's reach along n is n·(its box's centre) plus the most any of its points reaches past the
centre, plus Bullet's margin around them. The points are the vertices PyBullet reports for a link
whose shape is one mesh (its convex hull's, in the link's inertial frame, as the box is); the
margin is the least room the box leaves around them on any side (the box holds the shape and its
margin, so that room is at least the margin). Any other link takes its box's eight corners and no
margin (the box already holds the shape). Links no joint moves keep their points in the world.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.link_boxes import BOX_PAD
from telesim_gui.core.twin.link_frames import from_pose

CONTAINED = 1e-7  # m: a vertex this far outside the box means the frames are not what we think


class LinkHulls:
    def __init__(self, world, boxes):
        self.world, self.boxes = world, boxes
        self.points: dict[int, tuple[np.ndarray, float]] = {}  # link → (points about its box's centre, margin)
        for link in boxes.moving:
            _, _, half = boxes.local[link]
            self.points[link] = self._points(link, np.zeros(3), np.eye(3), np.array(boxes.centre[link]), np.array(half))
        self.refresh()

    def refresh(self) -> None:
        """Links no joint moves: their points in the world, about the centre of their world AABB."""
        robot, cid = self.world.robot, self.world.cid
        for link in self.boxes.still:
            box = self.boxes.fixed[link]
            centre, half = np.array(box[9:12]), np.array(box[12:15])
            state = (p.getBasePositionAndOrientation(robot, physicsClientId=cid) if link == -1 else
                     p.getLinkState(robot, link, computeForwardKinematics=True, physicsClientId=cid)[:2])
            f = from_pose(*state)
            self.points[link] = self._points(link, np.array(f[9:]), np.array(f[:9]).reshape(3, 3), centre, half)

    def _points(self, link: int, origin, rotation, centre, half) -> tuple[np.ndarray, float]:
        """(points about the box's centre along its axes, margin), from vertices in the inertial
        frame placed by (origin, rotation) in the box's axes."""
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        robot, cid = self.world.robot, self.world.cid
        shapes = p.getCollisionShapeData(robot, link, physicsClientId=cid)
        if len(shapes) != 1 or shapes[0][2] != p.GEOM_MESH:
            return corners, 0.0
        count, vertices = p.getMeshData(robot, link, physicsClientId=cid)
        if not count:
            return corners, 0.0
        points = np.asarray(vertices, float) @ rotation.T + origin - centre
        room = np.concatenate([half - BOX_PAD - points.max(axis=0), half - BOX_PAD + points.min(axis=0)])
        if room.min() < -CONTAINED:
            return corners, 0.0
        return np.ascontiguousarray(points), max(float(room.min()), 0.0)

    def reach(self, link: int, box, nx: float, ny: float, nz: float) -> float:
        """The most n·x over the link's shape, for its box (LinkBoxes.box) where it is now."""
        points, margin = self.points[link]
        r00, r01, r02, r10, r11, r12, r20, r21, r22, cx, cy, cz = box[:12]
        along = (r00 * nx + r10 * ny + r20 * nz, r01 * nx + r11 * ny + r21 * nz, r02 * nx + r12 * ny + r22 * nz)
        return nx * cx + ny * cy + nz * cz + float((points @ along).max()) + margin


def box_reach(box, nx: float, ny: float, nz: float) -> float:
    """The most n·x over a box (a scene body's, whose box is its shape)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, cx, cy, cz, hx, hy, hz = box
    return (nx * cx + ny * cy + nz * cz + hx * abs(nx * r00 + ny * r10 + nz * r20)
            + hy * abs(nx * r01 + ny * r11 + nz * r21) + hz * abs(nx * r02 + ny * r12 + nz * r22))
