"""Is a configuration safe? Planes, table and obstacles, the robot against itself, the workspace.

Checked on the twin's own collision shapes with PyBullet's distance queries, which cost about
5 µs per link pair; the whole-robot self query costs over 1 ms on the real meshes, so only pairs
that can meet are asked: not two links of the gripper, not a pair already
touching at home (a mount, a cover), not two rigid bodies joined by one joint (links fixed to each
other count as one body), and not a pair that stayed far apart over many random
configurations (the shoulder and the pedestal). The independent checker in the benchmark asks
every pair, so a pair wrongly left out here would show up there.

Between queries each distance is bounded from below by how far its two sides can have moved:
per item, the joints that move one side and not the other, times each joint's reach (m/rad).
A few of the soonest-due distances are also refreshed every cycle, so that distances measured
together do not all fall due together (160 queries in one Baxter cycle, seen before this).

A distance due is first bounded from below in floats, from boxes and hulls around the links
(collision_culling.py, link_boxes.py, link_hulls.py: exact and conservative, so the verdict is
the same); only one the bound cannot settle is measured, and PyBullet's joints are set to the
checked configuration only when one is (the workspace box is checked on the float kinematics' TCP).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.collision_cache import read_setup, setup_key, write_setup
from telesim_gui.core.twin.collision_culling import ItemBounds
from telesim_gui.core.twin.gripper_geometry import finger_links
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.safety_plane import plane_slab
from telesim_gui.core.twin.world import TwinWorld

SCENE_MARGIN = 0.005  # m kept between any link and the table or an obstacle
SELF_MARGIN = 0.005  # m kept between two links of the robot
# m kept from a safety plane: a distance query against a slab metres wide is only good to about
# 0.1 mm (seen between two query ranges on Baxter's fingers), so "on the plane" is not "behind it"
PLANE_MARGIN = 0.002
FAR_APART = 0.15  # m: a pair never closer than this over the samples cannot meet in one step
REACH_PAST_TCP = 0.25  # m: fingers and links that stick out beyond the TCP
QUERY_RANGE = 0.3  # m: distances beyond this are reported as this
REFRESH_PER_CYCLE = 2  # distances asked each cycle even before they are due (spreads the load)
REACH_SAFETY = 1.1  # sampled reaches are a maximum over samples, not a proof: widen them


@dataclass(frozen=True)
class Verdict:
    safe: bool
    reason: str = ""  # what would be hit, for the hold reason shown to people
    plane_distance: float = np.inf  # the closest any link comes to an enabled plane (m)


def _distance_of(point) -> float:
    return point[8]


def _subtree_links(model, joint_index: int) -> set[int]:
    """The child link of a joint and every link below it."""
    found = {joint_index}
    for link in model.names:
        walk = link
        while walk != -1:
            if walk == joint_index:
                found.add(link)
                break
            walk = model._parent(walk)
    return found


class CollisionModel:
    def __init__(self, world: TwinWorld, kin: ArmKinematics, *, samples: int = 300,
                 disabled: frozenset[frozenset[str]] = frozenset()):
        """`disabled`: link-name pairs the robot's SRDF says never to check."""
        self.world, self.kin, self.cid, self.robot = world, kin, world.cid, world.robot
        self.disabled = disabled
        profile = world.profile
        self.planes: list[tuple[str, int, float]] = []
        self.scene = []
        if profile.safety.collision_world.include_table:
            self.scene.append(("the table", world.objects["table"]))
        self.scene += [(name.split(":", 1)[1], body) for name, body in world.objects.items()
                       if name.startswith("obstacle:")]
        self.workspace = profile.safety.workspace
        self.names = {index: name for name, index in world.link_index.items()}
        self.moving = self._moving_links()
        self.geometric = [i for i in self.names if p.getCollisionShapeData(self.robot, i, physicsClientId=self.cid)]
        self.moving_geometric = [i for i in self.geometric if i in self.moving]
        self._sample_or_read(samples)
        g = profile.gripper
        span = abs(g.command_max - g.command_min) or 1.0
        self.gripper_lever = 0.15 * max((abs(j.closed - j.open) for j in g.joints), default=0.0) / span
        # Bounds need the float kinematics; without it every due distance is measured, as before.
        self.bounds = ItemBounds(self) if kin.frames is not None else None
        self._pending = None  # (q, gripper command) checked but not yet set in PyBullet
        self.set_planes(profile.safety.planes)

    @property
    def workspace(self):
        return self._workspace

    @workspace.setter
    def workspace(self, box) -> None:  # (the safety panel edits it live)
        self._workspace, self._box = box, (tuple(box.min), tuple(box.max))

    def set_planes(self, planes) -> None:
        """Replace the safety planes (the safety panel edits them live); cheap: no sampling."""
        for _name, body, _band in self.planes:
            p.removeBody(body, physicsClientId=self.cid)
        enabled = [pl for pl in planes if pl.enabled]
        self.planes = [(pl.name, plane_slab(self.cid, pl.point, pl.normal), pl.slow_band) for pl in enabled]
        self._build_items()
        if self.bounds is not None:
            self.bounds.build(self.items, {body: (pl.point, pl.normal) for pl, (_, body, _) in
                                           zip(enabled, self.planes, strict=True)})
        self._build_levers()
        self.plane_items = [i for i, it in enumerate(self.items) if it[5] is not None]
        bands = {body: band for _, body, band in self.planes}  # by body: two planes may share a name
        self.plane_bands = {i: bands[self.items[i][1]] for i in self.plane_items}
        # Never less than the item's margin: a distance not asked is known to be more than this,
        # and a plane with no slow band (0) must still be asked before a link is inside its margin.
        self.recheck_within = np.array([max(self.plane_bands.get(i, it[3]), it[3]) for i, it in enumerate(self.items)])
        self._recheck = self.recheck_within.tolist()
        self.band_of_item = np.array([self.plane_bands.get(i, 1.0) or 1.0 for i in range(len(self.items))])
        self.plane_mask = np.array([i in self.plane_bands and self.plane_bands[i] > 0 for i in range(len(self.items))],
                                   dtype=bool)

    def _sample_or_read(self, samples: int) -> None:
        """The pairs that can meet and each link's reach: sampled, or as sampled before for the
        same robot and code (collision_cache.py; seeded sampling gives the same answer)."""
        key = setup_key(self, samples)
        stored = read_setup(key, set(self.geometric), len(self.world.arm_indices)) if key else None
        if stored is None:
            self.pairs = self._pairs(samples)
            self._reach = self._reaches(samples=200)  # per link; planes come and go, links do not
            if key:
                write_setup(key, self.pairs, self.excluded_at_home, self._reach)
            return
        self.pairs, self.excluded_at_home, self._reach = stored
        self.kin.world.set_arm(self.kin.home)  # where sampling leaves the arm
        self.world.set_arm(self.kin.home)

    # --- which links and pairs ------------------------------------------------------------------
    def _parent(self, link: int) -> int:
        return -1 if link == -1 else p.getJointInfo(self.robot, link, physicsClientId=self.cid)[16]

    def _body_of(self, link: int) -> int:
        """The rigid body a link belongs to: links joined by fixed joints move as one (Baxter's
        cover shells, a gripper's mount), named by the topmost of them."""
        while link != -1:
            if p.getJointInfo(self.robot, link, physicsClientId=self.cid)[2] != p.JOINT_FIXED:
                return link
            link = self._parent(link)
        return -1

    def _adjacent(self, a: int, b: int) -> bool:
        """Same rigid body, or two bodies joined by one movable joint: they touch by design."""
        ba, bb = self._body_of(a), self._body_of(b)
        return ba == bb or (ba != -1 and self._body_of(self._parent(ba)) == bb) or (
            bb != -1 and self._body_of(self._parent(bb)) == ba)

    def _moving_links(self) -> set[int]:
        """Links that an arm joint moves: the first arm joint's child and everything below it."""
        return _subtree_links(self, self.world.arm_indices[0])

    def _pairs(self, samples: int) -> list[tuple[int, int]]:
        # The gripper's own links (palm and fingers) touch by design when it closes.
        gripper = set().union(*finger_links(self.world).values()) if self.world.profile.gripper.joints else set()
        gripper |= {self._parent(self.world.joint_index[j.name]) for j in self.world.profile.gripper.joints}
        candidates = []
        for a in self.moving_geometric:
            for b in self.geometric:
                if b in self.moving and b <= a:
                    continue  # each moving pair once
                if self._adjacent(a, b) or frozenset((self.names[a], self.names[b])) in self.disabled:
                    continue
                if a in gripper and b in gripper:
                    continue
                candidates.append((a, b))
        self.kin.world.set_arm(self.kin.home)
        touching_at_home = {pr for pr in candidates if self._pair_distance(pr, SELF_MARGIN) < SELF_MARGIN}
        candidates = [pr for pr in candidates if pr not in touching_at_home]
        rng = np.random.default_rng(3)
        closest = {pr: np.inf for pr in candidates}
        for _ in range(samples):
            self.world.set_arm(rng.uniform(self.kin.lower, self.kin.upper))
            for pr in candidates:
                if closest[pr] > FAR_APART:
                    closest[pr] = min(closest[pr], self._pair_distance(pr, FAR_APART))
        self.world.set_arm(self.kin.home)
        self.excluded_at_home = sorted(touching_at_home)
        return [pr for pr in candidates if closest[pr] <= FAR_APART]

    def _upstream(self, link: int) -> set[int]:
        """Positions (in the arm's joint list) of the arm joints that move `link`."""
        arm = {j: k for k, j in enumerate(self.world.arm_indices)}
        found, walk = set(), link
        while walk != -1:
            if walk in arm:
                found.add(arm[walk])
            walk = self._parent(walk)
        return found

    def _reaches(self, samples: int) -> dict[int, np.ndarray]:
        """reach[link][k]: how far any point of `link` moves per unit of arm joint k (m/rad).

        For a revolute joint, a point moves at most its distance from the joint's origin per
        radian: bounded by the farthest the link's frame gets from it over random
        configurations plus the link's own radius (its box corners from its frame). A prismatic
        joint moves everything below it one for one. Zero for a joint that does not move it.
        """
        cid, robot = self.cid, self.robot
        joints = self.world.arm_indices
        links = [i for i in self.geometric if i != -1]
        self.world.set_arm(self.kin.home)
        radius = {}
        for link in self.geometric:
            lo, hi = p.getAABB(robot, link, physicsClientId=cid)
            origin = (np.array(p.getBasePositionAndOrientation(robot, physicsClientId=cid)[0]) if link == -1
                      else np.array(p.getLinkState(robot, link, computeForwardKinematics=True, physicsClientId=cid)[4]))
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            radius[link] = float(np.max(np.linalg.norm(corners - origin, axis=1)))
        far = {link: np.zeros(len(joints)) for link in links}
        indices = sorted(set(links) | set(joints))
        rng = np.random.default_rng(5)
        for _ in range(samples):
            self.world.set_arm(rng.uniform(self.kin.lower, self.kin.upper))
            states = p.getLinkStates(robot, indices, computeForwardKinematics=True, physicsClientId=cid)
            where = {i: np.array(st[4]) for i, st in zip(indices, states, strict=True)}
            for link in links:
                d = np.array([np.linalg.norm(where[link] - where[j]) for j in joints])
                far[link] = np.maximum(far[link], d)
        self.world.set_arm(self.kin.home)
        prismatic = np.array([p.getJointInfo(robot, j, physicsClientId=cid)[2] == p.JOINT_PRISMATIC for j in joints])
        reach = {-1: np.zeros(len(joints))} if -1 in self.geometric else {}
        for link in links:
            moved = np.zeros(len(joints), dtype=bool)
            moved[list(self._upstream(link))] = True
            r = np.where(prismatic, 1.0, REACH_SAFETY * (far[link] + radius[link]) + 0.01)
            reach[link] = np.where(moved, r, 0.0)
        return reach

    def _build_levers(self) -> None:
        """Per item, how far its distance can shrink per unit of each arm joint and of the gripper.

        Joints that move both sides move them as one rigid piece and cannot change the distance,
        so a pair counts only the joints that move one side and not the other.
        """
        reach = self._reach
        upstream = {link: self._upstream(link) for link in self.geometric}
        gripper_moved = set()
        for gj in self.world.profile.gripper.joints:
            gripper_moved |= _subtree_links(self, self.world.joint_index[gj.name])
        rows, grip = [], []
        for link, body, other, *_ in self.items:
            row = reach[link].copy()
            moved_by_gripper = link in gripper_moved
            if body == self.robot:  # a pair of the robot's own links
                common = upstream[link] & upstream[other]
                row = reach[link] + reach[other]
                row[list(common)] = 0.0
                moved_by_gripper = moved_by_gripper or other in gripper_moved
            rows.append(row)
            grip.append(self.gripper_lever if moved_by_gripper else 0.0)
        self.lever_rows = np.array(rows).reshape(len(self.items), len(self.world.arm_indices))
        self.gripper_rows = np.array(grip)

    def _pair_distance(self, pair, threshold: float) -> float:
        pts = p.getClosestPoints(self.robot, self.robot, threshold, pair[0], pair[1], physicsClientId=self.cid)
        return min((pt[8] for pt in pts), default=np.inf)

    # --- the check ------------------------------------------------------------------------------
    def _build_items(self) -> None:
        """Every distance the check needs: (link A, body B, link B, margin, what it is)."""
        items = []
        for name, body, _band in self.planes:
            items += [(link, body, -1, PLANE_MARGIN, f"the safety plane '{name}'", name)
                      for link in self.moving_geometric]
        for name, body in self.scene:
            items += [(link, body, -1, SCENE_MARGIN, name, None) for link in self.moving_geometric]
        items += [(a, self.robot, b, SELF_MARGIN, self.names[b], None) for a, b in self.pairs]
        self.items = items
        self.distance = np.full(len(items), QUERY_RANGE)
        self.due = np.zeros(len(items))  # travel at which each distance must be asked again
        self.travel = np.zeros(len(items))  # how far each distance can have shrunk, summed
        self.last_q = None
        self._gripper_set = None

    def invalidate(self) -> None:
        """Forget what is known: the robot was moved by something other than check()."""
        self.due[:] = 0.0
        self.last_q = None
        self._gripper_set = None
        if self.bounds is not None:
            self.bounds.refresh()

    def _advance(self, q, gripper_command) -> None:
        """Add how far any point of the robot can have moved since the last check."""
        q = np.asarray(q, dtype=float)
        g = 0.0 if gripper_command is None else float(gripper_command)
        if self.last_q is None:
            self.due[:] = self.travel  # unknown: every distance is asked again
        else:
            moved = self.lever_rows @ np.abs(q - self.last_q[0])
            if g != self.last_q[1]:  # (the gripper's term is exactly zero otherwise)
                moved = moved + abs(g - self.last_q[1]) * self.gripper_rows
            self.travel += moved
        self.last_q = (q.copy(), g)

    def check(self, q, gripper_command: float | None = None) -> Verdict:
        """Set the twin to q (and the gripper) and say whether it is safe, and how close to planes.

        A distance already known to be large is not asked again until the robot can have moved
        that far (levers × joint travel), so a cycle away from everything costs a few queries.
        """
        self._advance(q, gripper_command)
        self._pending = (q, gripper_command)
        if self.bounds is None:
            self._set_pending()
            tcp = self.kin.tcp_position().tolist()
        else:
            tcp = self.bounds.start(self.last_q[0].tolist(), gripper_command)
        (x0, y0, z0), (x1, y1, z1) = self._box
        x, y, z = tcp
        if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):  # workspace.contains, on floats
            return Verdict(False, "the TCP would leave the workspace box")
        travel = self.travel
        due = (self.due <= travel).nonzero()[0]
        for i in due.tolist():
            unsafe = self._ask(i, float(travel[i]))
            if unsafe:
                return unsafe
        spare = REFRESH_PER_CYCLE - len(due)
        if spare > 0 and len(self.items) > spare:
            for i in (self.due - travel).argpartition(spare)[:spare].tolist():
                unsafe = self._ask(i, float(travel[i]))
                if unsafe:
                    return unsafe
        return Verdict(True, "", self._plane_ratio(travel))

    def _set_pending(self) -> None:
        """Set PyBullet's joints to the configuration being checked (before its first query)."""
        q, gripper_command = self._pending
        self._pending = None
        if gripper_command is not None and gripper_command != self._gripper_set:
            self.world.set_arm_and_gripper(q, gripper_command)  # one reset, the same frames
            self._gripper_set = gripper_command
        else:
            self.world.set_arm(q)

    def _bounded(self, i: int, travel: float) -> bool:
        """True if item i's bound settles it: more than its recheck distance away, asked again
        once the travel could have brought it there (the rule _ask uses for a measurement)."""
        recheck = self._recheck[i]
        # The shapes' own reach is worth working out only for an item last measured outside its
        # recheck distance: one inside it (in a plane's band) is measured again anyway.
        near = float(self.distance[i]) <= recheck
        slack = min(self.bounds.bound(i, recheck + 1e-9, boxes_only=near), QUERY_RANGE) - recheck
        if slack <= 1e-9:  # (> 1e-12: never counted as measured inside a band, see _plane_ratio)
            return False
        if travel + slack > self.due[i]:
            self.due[i] = travel + slack
        return True

    def _ask(self, i: int, travel: float) -> Verdict | None:
        """Measure item i now (unless its bound settles it); the verdict if it is inside its
        margin, else None."""
        if self.bounds is not None and self._bounded(i, travel):
            return None
        if self._pending is not None:
            self._set_pending()
        link, body, other, margin, what, plane = self.items[i]
        pts = p.getClosestPoints(self.robot, body, QUERY_RANGE, link, other, physicsClientId=self.cid)
        closest = min(pts, key=_distance_of) if pts else None
        d = closest[8] if pts else QUERY_RANGE
        if closest is not None and self.bounds is not None:
            self.bounds.measured(i, closest[7])
        self.distance[i] = d
        # Ask again once the link could be inside the margin — for a plane, inside its slow
        # band, so the slow-down always works from a measured distance, never a guess.
        self.due[i] = travel + max(d - self._recheck[i], 0.0)  # (floats: numpy's scalars cost 10×)
        if d < margin:
            self.due[i] = 0.0  # ask again next time: the command will change
            verb = "cross" if plane is not None else "touch"
            return Verdict(False, f"{self.names[link]} would {verb} {what}")
        return None

    def _plane_ratio(self, travel: float) -> float:
        """(distance to the nearest plane / its slow band); 1 or more outside every band.

        A plane distance not asked this cycle is known to be outside its band (see check)."""
        asked = (self.plane_mask & (self.due <= travel + 1e-12)).nonzero()[0]  # measured inside its band
        if not len(asked):
            return np.inf
        return float((self.distance[asked] / self.band_of_item[asked]).min())
