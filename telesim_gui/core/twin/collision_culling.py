"""Lower bounds on the collision check's distances at the configuration it checks, in floats.

Set up per configuration by `start(q, gripper)`, which also gives the TCP (for the workspace
box) from the same frames; `bound(i, need)` is then a lower bound on item i's distance (what
PyBullet would measure, see link_boxes.py for why), worked out only as far as it takes to tell
whether it is above `need`: from the links' boxes first, then along a direction from the shapes'
points (link_hulls.py) — the plane's normal, or the direction between the closest points when
the item was last measured (`measured`). The arm's frames are worked out once per configuration,
the gripper's fingers' only when an item of theirs is asked.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.link_boxes import (
    CULL_PAD,
    LinkBoxes,
    aabb_box,
    aabb_gap,
    line_gap,
    plane_gap,
)
from telesim_gui.core.twin.link_frames import LinkFrames
from telesim_gui.core.twin.link_hulls import LinkHulls, box_reach

PLANE, SCENE, PAIR = 0, 1, 2


class ItemBounds:
    def __init__(self, model):
        """`model`: the CollisionModel (its world, kinematics, links and items)."""
        world, kin = model.world, model.kin
        self.world, self.kin = world, kin
        self.frames = LinkFrames(world, [*model.moving_geometric, kin.tcp_index], tree=kin.frames.tree)
        self.boxes = LinkBoxes(world, self.frames, model.moving, model.geometric)
        self.hulls = LinkHulls(world, self.boxes)
        self.specs: list[tuple] = []
        self.directions: dict[int, tuple] = {}  # item → its last closest-point direction, in its link's box axes
        self._slots: list = []
        self._values: list[float] = []
        self._gripper: float | None = None
        self._complete = True
        self._cache: dict[int, tuple] = {}

    def build(self, items, planes) -> None:
        """Per item what its bound is taken against: a plane (normal, offset), a scene body's
        box, or another of the robot's links. `planes`: body → (point, normal)."""
        specs = []
        for link, body, other, *_ in items:
            if body in planes:
                point, normal = planes[body]
                n = np.asarray(normal, float) / np.linalg.norm(normal)
                specs.append((PLANE, link, (*n.tolist(), float(n @ np.asarray(point, float)))))
            elif body == self.world.robot:
                specs.append((PAIR, link, other))
            else:
                lo, hi = p.getAABB(body, -1, physicsClientId=self.world.cid)
                specs.append((SCENE, link, aabb_box(lo, hi)))  # (a box: the table, an obstacle)
        self.specs = specs
        self.directions = {}

    def refresh(self) -> None:
        """The joints neither arm nor gripper, and the links they hold, as PyBullet has them now
        (only they move those links: if none of them moved, nothing did)."""
        if self.frames.refresh():
            self.boxes.refresh()
            self.hulls.refresh()

    def measured(self, i: int, normal_on_other) -> None:
        """Item i was just measured at the configuration started: remember the direction from its
        link towards the other side (PyBullet's normal on the other side points back), in the
        link's own box axes, so that it turns with the link."""
        r = self._box(self.specs[i][1])
        nx, ny, nz = (-float(v) for v in normal_on_other)
        self.directions[i] = (r[0] * nx + r[3] * ny + r[6] * nz, r[1] * nx + r[4] * ny + r[7] * nz,
                              r[2] * nx + r[5] * ny + r[8] * nz)

    def start(self, q: list[float], gripper: float | None) -> tuple[float, float, float]:
        """Bounds from now on are at arm values q and gripper command `gripper` (None: the world's
        gripper as it is); returns the TCP's position there."""
        self._values, self._gripper = q, gripper
        self._slots = self.kin.frames.slots(q)
        self._complete = False
        self._cache = {}
        return self.kin.tcp_point(q, self._slots)

    def _box(self, link: int) -> tuple:
        box = self._cache.get(link)
        if box is None:
            if not self._complete and link not in self.boxes.fixed and self._slots[self.frames.tree.link[link][0]] is None:
                self.frames.slots(self._values, self._gripper_values(), self._slots)
                self._complete = True
            box = self._cache[link] = self.boxes.box(link, self._slots)
        return box

    def _gripper_values(self) -> list[float]:
        world = self.world
        command = self._gripper if self._gripper is not None else world.gripper_command
        if not world.gripper_indices:
            return []
        if command is None:  # someone set the joints some other way: as PyBullet has them
            return [s[0] for s in p.getJointStates(world.robot, world.gripper_indices, physicsClientId=world.cid)]
        return [v[0] for v in world._gripper_values(command)]

    def bound(self, i: int, need: float, boxes_only: bool = False) -> float:
        """At most item i's distance; worked out only until it is known to be above `need` or not
        (`boxes_only`: from the boxes alone, the cheap part)."""
        kind, link, other = self.specs[i]
        box = self._box(link)
        if kind == PLANE:
            nx, ny, nz, offset = other
            gap = plane_gap(box, nx, ny, nz, offset)
            if gap > need or boxes_only:
                return gap
            return -self.hulls.reach(link, box, -nx, -ny, -nz) - offset - CULL_PAD
        if kind == SCENE:
            gap = aabb_gap(box, other)
        else:
            other_box = self._box(other)
            gap = line_gap(box, other_box)
            if gap <= need:
                gap = max(gap, aabb_gap(box, other_box))
        direction = self.directions.get(i)
        if gap > need or direction is None or boxes_only:
            return gap
        r = box
        lx, ly, lz = direction  # back into the world with the link's box axes as it is now
        nx, ny, nz = r[0] * lx + r[1] * ly + r[2] * lz, r[3] * lx + r[4] * ly + r[5] * lz, r[6] * lx + r[7] * ly + r[8] * lz
        far = box_reach(other, -nx, -ny, -nz) if kind == SCENE else self.hulls.reach(other, other_box, -nx, -ny, -nz)
        return max(gap, -far - self.hulls.reach(link, box, nx, ny, nz) - CULL_PAD)
