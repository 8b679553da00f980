"""Grasping in the task's physics: closing fingers take a cube, the hand carries it, opening lets go.

Each robot reaches one cube of its layout pointing straight down, its fingers square to the cube's
faces; the arm is driven through the twin's IK, the gripper ramped as an operator would close it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.grasp import CONTACT_M, MIN_CLOSING, RELEASE_OPENING
from telesim_gui.core.task.physics import TaskPhysics, tcp_pose_of
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.gripper_geometry import finger_links
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.transforms import quat_about_z, quat_from_matrix
from telesim_gui.core.twin.world import TwinWorld

DT = 1.0 / 120.0  # the arm and gripper are commanded every DT (two physics steps)
LIFT = 0.10
CUBE = {"ur3_t42": "left", "baxter": "right"}  # a cube each arm reaches pointing straight down


def _down(yaw: float) -> np.ndarray:
    """TCP orientation pointing straight down, its x axis at `yaw` about the vertical."""
    x = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return quat_from_matrix(np.column_stack([x, np.cross(z, x), z]))


def _solved(res) -> bool:
    return res.position_error < 1e-3 and res.angle_error < 1e-2


@dataclass
class Rig:
    name: str
    loaded: object
    physics: TaskPhysics
    world: TwinWorld
    kin: ArmKinematics
    cube: str
    centre: np.ndarray  # the cube's centre, at rest on its vertex
    orientation: np.ndarray
    grasp_dz: float  # how far above the cube's centre the TCP grasps
    q_above: np.ndarray  # LIFT above the grasp
    q_grasp: np.ndarray

    @property
    def task(self):
        return self.loaded.profile.task

    @property
    def gripper(self):
        return self.loaded.profile.gripper

    def ik(self, position, seed) -> np.ndarray:
        res = self.kin.solve(position, self.orientation, seed=seed)
        assert _solved(res), f"{self.name}: no IK to {position}"
        return res.q

    def rest_z(self) -> float:
        return self.task.table.top_z + self.task.cube_size / 2


def _finger_low(world: TwinWorld, q, command) -> float:
    """Lowest point of the fingers' links at q and the gripper command (z, m)."""
    world.set_arm(q)
    world.set_gripper(command)
    links = set().union(*finger_links(world).values())
    return min(p.getAABB(world.robot, link, physicsClientId=world.cid)[0][2] for link in links)


def _build(name: str) -> Rig:
    loaded = load_profile(name, deep=False)
    task, g = loaded.profile.task, loaded.profile.gripper
    physics = TaskPhysics(loaded)
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    cube = next(c for c in task.cubes if c.name == CUBE[name])
    centre = np.array(task.cube_position(cube))
    # Fingers square to the cube's faces (any quarter turn), from home or else a few other seeds.
    rng = np.random.default_rng(7)
    seeds = [kin.home] + [rng.uniform(kin.lower, kin.upper) for _ in range(8)]
    found = None
    for seed in seeds:
        for k in range(4):
            orientation = _down(cube.yaw + k * np.pi / 2)
            res = kin.solve(centre + [0, 0, 0.01 + LIFT], orientation, seed=seed)
            if _solved(res):
                found = orientation, res.q
                break
        if found:
            break
    assert found, f"{name}: the {cube.name} cube is out of reach pointing down"
    orientation, q_above = found
    # About 1 cm above the cube's centre, higher if the fingertips would be inside the table.
    dz = 0.01
    while True:
        res = kin.solve(centre + [0, 0, dz], orientation, seed=q_above)
        assert _solved(res)
        low = min(_finger_low(world, res.q, c) for c in (g.command_min, g.command_max))
        if low >= task.table.top_z - 1e-3 or dz >= 0.45 * task.cube_size:
            break
        dz += 0.0025
    assert low >= task.table.top_z - 1e-3, f"{name}: fingertips in the table at every grasp height"
    q_grasp = res.q
    q_above = kin.solve(centre + [0, 0, dz + LIFT], orientation, seed=q_grasp).q
    return Rig(name, loaded, physics, world, kin, cube.name, centre, orientation, dz, q_above, q_grasp)


@pytest.fixture(scope="module", params=["ur3_t42", "baxter"])
def rig(request):
    r = _build(request.param)
    yield r
    r.physics.close()
    r.world.close()


class Hand:
    """The operator: moves the arm (joint space, linearly) and the gripper over simulated time."""

    def __init__(self, rig: Rig):
        self.rig, self.physics = rig, rig.physics
        self.t = rig.physics.t if rig.physics.t is not None else 0.0
        self.q = np.array(rig.loaded.profile.arm.home, float)
        self.command = rig.gripper.command_min
        self.held_seen: set[str | None] = set()
        self.physics.advance(self.t, self.q, self.command)

    def run(self, seconds: float, q=None, command=None) -> None:
        q0, c0 = self.q, self.command
        q1 = q0 if q is None else np.asarray(q, float)
        c1 = c0 if command is None else command
        n = max(1, int(round(seconds / DT)))
        for i in range(1, n + 1):
            s = i / n
            self.t += DT
            self.physics.advance(self.t, q0 + s * (q1 - q0), c0 + s * (c1 - c0))
            self.held_seen.add(self.physics.grasp.held)
        self.q, self.command = q1, c1

    def ratio(self, r: float) -> float:
        g = self.rig.gripper
        return g.command_min + r * (g.command_max - g.command_min)

    def cube(self):
        return next(c for c in self.physics.cube_states() if c.name == self.rig.cube)

    def cube_in_hand(self) -> np.ndarray:
        """The cube's centre in the TCP frame."""
        tcp_p, tcp_q = tcp_pose_of(self.physics)
        inv_p, inv_q = p.invertTransform(tcp_p.tolist(), tcp_q.tolist())
        return np.array(p.multiplyTransforms(inv_p, inv_q, self.cube().position, (0, 0, 0, 1))[0])

    # --- the moves of a pick ------------------------------------------------------------------------
    def go_above(self, command=None) -> None:
        self.run(0.6, self.rig.q_above, command)

    def go_down(self) -> None:
        self.run(0.6, self.rig.q_grasp)

    def close(self, seconds: float = 0.5) -> None:
        self.run(seconds, command=self.ratio(1.0))

    def lift(self) -> None:
        self.run(1.0, self.rig.q_above)

    def open(self) -> None:
        self.run(0.4, command=self.ratio(0.0))

    def grasp_and_lift(self) -> tuple[np.ndarray, np.ndarray]:
        """(cube in the hand when taken, and after the lift)."""
        self.go_above()
        self.go_down()
        self.close()
        assert self.physics.grasp.held == self.rig.cube, f"{self.rig.name}: the closing fingers took nothing"
        taken = self.cube_in_hand()
        self.lift()
        return taken, self.cube_in_hand()


@pytest.fixture
def hand(rig):
    """The arm at home, the gripper open, the cubes back on the triangle."""
    h = Hand(rig)
    h.run(DT)
    rig.physics.reset_cubes()
    h.run(0.1)
    assert rig.physics.grasp.held is None
    h.held_seen.clear()
    return h


# --- taking and carrying ----------------------------------------------------------------------------
def test_closing_around_a_cube_takes_it_and_lifting_carries_it(rig, hand):
    assert hand.cube().position[2] == pytest.approx(rig.rest_z(), abs=1e-3)
    hand.go_above()
    hand.go_down()
    assert rig.physics.grasp.held is None  # the open hand went down around it
    grasps = rig.physics.grasp.grasps
    hand.close()
    assert rig.physics.grasp.held == rig.cube
    assert rig.physics.grasp.grasps == grasps + 1
    assert MIN_CLOSING <= rig.physics.grasp.pinch_ratio < 1.0
    state = hand.cube()
    assert state.held
    assert np.linalg.norm(np.array(state.position) - rig.centre) < 3e-3  # taken where it stood
    taken = hand.cube_in_hand()
    hand.lift()
    state = hand.cube()
    assert state.held and rig.physics.grasp.held == rig.cube
    assert state.position[2] - rig.centre[2] == pytest.approx(LIFT, abs=5e-3)
    assert np.linalg.norm(hand.cube_in_hand() - taken) < 0.01  # where it was in the hand
    others = [c for c in rig.physics.cube_states() if c.name != rig.cube]
    assert not any(c.held for c in others)


def test_a_gripper_shut_in_one_step_around_a_cube_still_takes_it(rig, hand):
    hand.go_above()
    hand.go_down()
    hand.run(DT, command=hand.ratio(1.0))  # a trigger pressed: open to shut between two steps
    assert rig.physics.grasp.held == rig.cube
    # Taken where the fingers met the cube on their way, not at the shut gripper...
    pinch = rig.physics.grasp.pinch_ratio
    assert MIN_CLOSING <= pinch < 0.6
    taken = hand.cube_in_hand()
    hand.lift()
    assert hand.cube().position[2] - rig.centre[2] == pytest.approx(LIFT, abs=5e-3)
    assert np.linalg.norm(hand.cube_in_hand() - taken) < 0.01
    # ...so opening just past that lets go, as it would after a slow closing.
    hand.run(0.2, command=hand.ratio(max(pinch - RELEASE_OPENING - 0.02, 0.0)))
    assert rig.physics.grasp.held is None


def test_opening_lets_go_and_the_cube_falls_back_to_the_table(rig, hand):
    hand.grasp_and_lift()
    above = np.array(hand.cube().position)
    hand.open()
    assert rig.physics.grasp.held is None
    assert not hand.cube().held
    hand.run(1.0)
    state = hand.cube()
    assert state.position[2] == pytest.approx(rig.rest_z(), abs=3e-3)
    assert np.linalg.norm(np.array(state.position[:2]) - above[:2]) < 0.02
    assert state.speed < 0.02
    assert rig.physics.grasp.held is None


def test_reset_cubes_lets_go_of_a_held_cube(rig, hand):
    hand.grasp_and_lift()
    rig.physics.reset_cubes()
    assert rig.physics.grasp.held is None
    hand.run(0.3)
    assert rig.physics.grasp.held is None
    assert np.linalg.norm(np.array(hand.cube().position) - rig.centre) < 1e-3


def test_a_shut_gripper_lowered_onto_a_cube_does_not_take_it(rig, hand):
    hand.run(0.3, command=hand.ratio(1.0))  # shut at home, far from any cube
    hand.go_above()
    hand.go_down()  # the shut fingers are pushed into the cube
    hand.run(0.3)
    hand.lift()
    assert hand.held_seen == {None}
    hand.run(1.0)
    state = hand.cube()
    assert not state.held
    assert state.position[2] < rig.rest_z() + 0.02  # not carried up


def _finger_gaps(rig: Rig) -> dict[str, float]:
    """Each finger's distance to the cube in the physics (m)."""
    hand, body = rig.physics.hand, rig.physics.cubes[rig.cube]
    out = {}
    for finger in hand.fingers:
        points = [pt[8] for part in hand.finger_bodies(finger)
                  for pt in p.getClosestPoints(part, body, 0.05, physicsClientId=rig.physics.cid)]
        out[finger] = min(points) if points else np.inf
    return out


def test_the_open_gripper_never_holds(rig, hand):
    # Moved down around the cube, about and up again, wide open: nothing taken.
    hand.go_above()
    hand.go_down()
    hand.run(0.5)
    hand.lift()
    assert hand.held_seen == {None}
    assert np.linalg.norm(np.array(hand.cube().position) - rig.centre) < 2e-3
    # The cube turned in place until its corners all but touch both open fingers.
    hand.go_down()
    for deg in np.arange(0.0, 46.0, 0.5):
        rig.physics.place_cube(rig.cube, rig.centre, quat_about_z(np.radians(deg)).tolist())
        gaps = _finger_gaps(rig)
        if all(5e-4 < gap < CONTACT_M - 5e-4 for gap in gaps.values()):
            break
    else:
        pytest.fail(f"{rig.name}: no turn of the cube touches both open fingers: {gaps}")
    hand.run(0.2)
    assert all(gap < CONTACT_M for gap in _finger_gaps(rig).values())
    # Closing, but not yet by MIN_CLOSING of the span: still not held.
    hand.run(0.4, command=hand.ratio(MIN_CLOSING * 0.8))
    assert hand.held_seen == {None}
    # Closing on past it: the same contact is a grasp (so the contact was real).
    hand.run(0.2, command=hand.ratio(MIN_CLOSING * 3))
    assert rig.physics.grasp.held == rig.cube


def test_a_released_cube_collides_with_the_hand_again(rig, hand):
    hand.grasp_and_lift()
    hand.open()
    hand.run(1.0)
    assert rig.physics.grasp.held is None
    landed = np.array(hand.cube().position)
    assert landed[2] == pytest.approx(rig.rest_z(), abs=3e-3)
    # The shut hand comes in sideways from the base's side, at grasp height, through the cube.
    inward = -landed[:2] / np.linalg.norm(landed[:2])
    tcp_z = landed[2] + rig.grasp_dz
    start = np.array([*(landed[:2] + 0.09 * inward), tcp_z])
    hand.run(0.3, command=hand.ratio(1.0))
    q = rig.ik(start + [0, 0, LIFT], hand.q)
    hand.run(0.6, q)
    hand.run(0.6, rig.ik(start, q))
    assert np.linalg.norm(np.array(hand.cube().position) - landed) < 1e-3  # not touched yet
    for s in np.linspace(0.1, 1.0, 10):
        hand.run(0.1, rig.ik(start + s * (np.array([*landed[:2], tcp_z]) - start), hand.q))
    hand.run(0.5)
    moved = np.array(hand.cube().position) - landed
    assert np.dot(moved[:2], -inward) > 0.02, f"{rig.name}: the hand went through the cube"
    assert rig.physics.grasp.held is None


# --- known defects --------------------------------------------------------------------------------
def test_fingers_closing_over_the_top_face_do_not_take_the_cube(rig, hand):
    body = rig.physics.cubes[rig.cube]
    cube_top = rig.centre[2] + rig.task.cube_size / 2
    ratios = np.linspace(0.0, 1.0, 21)

    def lowest_finger(q) -> float:
        lows = []
        for r in ratios:
            rig.physics.hand.follow(q, hand.ratio(r))
            lows += [p.getAABB(b, physicsClientId=rig.physics.cid)[0][2]
                     for f in rig.physics.hand.fingers for b in rig.physics.hand.finger_bodies(f)]
        return min(lows)

    # The lowest TCP at which no finger, open, closed or in between, reaches below the top face.
    dz, q = rig.grasp_dz + LIFT, rig.q_above
    while True:
        q_next = rig.ik(rig.centre + [0, 0, dz - 0.001], q)
        if lowest_finger(q_next) < cube_top + 5e-4:
            break
        dz, q = dz - 0.001, q_next
    # There the closing fingertips come within CONTACT_M of the top face (all of them at once)...
    touching = False
    for r in ratios:
        rig.physics.hand.follow(q, hand.ratio(r))
        touching |= all(any(p.getClosestPoints(b, body, CONTACT_M, physicsClientId=rig.physics.cid)
                            for b in rig.physics.hand.finger_bodies(f)) for f in rig.physics.hand.fingers)
    rig.physics.hand.follow(hand.q, hand.command)
    assert touching, f"{rig.name}: the set-up does not bring the fingertips to the top face"
    # ...but nothing is between them: closing there is no pinch.
    hand.go_above()
    hand.run(0.6, q)
    hand.close()
    hand.run(1.0, rig.q_above)
    assert rig.physics.grasp.held is None
    assert hand.cube().position[2] < rig.rest_z() + 0.01


def test_the_fingers_in_the_physics_are_the_twins_fingers(rig, hand):
    world, physics = rig.world, rig.physics
    g = rig.gripper
    for command in (g.command_min, g.command_max):
        world.set_arm(rig.q_grasp)
        world.set_gripper(command)
        physics.hand.follow(rig.q_grasp, command)
        for finger, links in finger_links(world).items():
            twin = np.array([p.getAABB(world.robot, link, physicsClientId=world.cid) for link in links
                             if p.getCollisionShapeData(world.robot, link, physicsClientId=world.cid)])
            ours = np.array([p.getAABB(b, physicsClientId=physics.cid) for b in physics.hand.finger_bodies(finger)])
            # The same extent, give or take the collision margins and the twin's meshed cylinders
            # (the physics keeps true ones): 3.0 mm apart measured on Baxter's finger pads.
            assert twin[:, 0].min(axis=0) == pytest.approx(ours[:, 0].min(axis=0), abs=4e-3), finger
            assert twin[:, 1].max(axis=0) == pytest.approx(ours[:, 1].max(axis=0), abs=4e-3), finger
    physics.hand.follow(hand.q, hand.command)
