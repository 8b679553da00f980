"""The task's physics: cubes that rest, fall and stack at 240 Hz, and a hand that follows the arm."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.task.physics import MAX_CATCH_UP_STEPS, PHYSICS_HZ, TaskPhysics
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.kinematics import DOWN, ArmKinematics
from telesim_gui.core.twin.transforms import quat_about_z
from telesim_gui.core.twin.world import TwinWorld

DT = 1.0 / 120.0  # how often the tests move the arm: two physics steps a call


@pytest.fixture(scope="module")
def loaded():
    return load_profile("ur3_t42", deep=False)


@pytest.fixture(scope="module")
def physics_world(loaded):
    physics = TaskPhysics(loaded)
    world = TwinWorld(loaded.profile, loaded.urdf_path)  # an independent kinematic twin
    yield physics, world
    physics.close()
    world.close()


@pytest.fixture
def physics(physics_world, loaded):
    """The module's physics with the arm at home, the gripper open and the cubes on the triangle."""
    physics, _ = physics_world
    t = physics.t if physics.t is not None else 0.0
    physics.advance(t, loaded.profile.arm.home, loaded.profile.gripper.command_min)
    physics.advance(t + DT, loaded.profile.arm.home, loaded.profile.gripper.command_min)
    physics.reset_cubes()
    return physics


@pytest.fixture
def world(physics_world):
    return physics_world[1]


def _run(physics, seconds: float, q=None, command=None, *, q_to=None) -> None:
    """Advance the physics clock by `seconds`, the arm moving linearly from q (home by default)
    to q_to, the gripper at `command` (open by default)."""
    q = np.asarray(physics.profile.arm.home if q is None else q, float)
    q_to = q if q_to is None else np.asarray(q_to, float)
    command = physics.profile.gripper.command_min if command is None else command
    n = max(1, int(round(seconds / DT)))
    t0 = physics.t
    for i in range(1, n + 1):
        physics.advance(t0 + i * DT, q + (q_to - q) * i / n, command)


def _positions(physics) -> dict[str, np.ndarray]:
    return {c.name: np.array(c.position) for c in physics.cube_states()}


def _rest_z(task) -> float:
    return task.table.top_z + task.cube_size / 2


# --- the cubes --------------------------------------------------------------------------------------
def test_cubes_at_rest_stay_put_on_their_triangle(physics, loaded):
    task = loaded.profile.task
    _run(physics, 2.0)
    states = {c.name: c for c in physics.cube_states()}
    assert sorted(states) == sorted(c.name for c in task.cubes)
    for cube in task.cubes:
        s = states[cube.name]
        assert np.linalg.norm(np.array(s.position) - task.cube_position(cube)) < 1e-3, cube.name
        assert s.position[2] == pytest.approx(_rest_z(task), abs=1e-3)
        assert s.speed < 1e-2 and s.spin < 1e-1 and not s.held
        assert abs(np.dot(s.orientation, quat_about_z(cube.yaw))) > 1 - 1e-5  # not tipped or turned


def test_resting_cubes_do_not_creep(physics, loaded):
    task = loaded.profile.task
    _run(physics, 0.5)
    before = _positions(physics)
    _run(physics, 10.0)  # ~14 µm/s without friction anchors: 0.14 mm here, 8 mm over a task phase
    after = _positions(physics)
    for cube in task.cubes:
        assert np.linalg.norm(after[cube.name] - before[cube.name]) < 3e-5, cube.name


def test_a_cube_placed_20_cm_up_falls_and_rests_on_the_table(physics, loaded):
    task = loaded.profile.task
    name = task.cubes[0].name
    x, y = task.target.xy
    start = _rest_z(task) + 0.20
    physics.place_cube(name, (x, y, start))
    _run(physics, 0.1)
    z = _positions(physics)[name][2]
    assert _rest_z(task) + 0.1 < z < start - 0.02  # falling (½ g t² ≈ 5 cm after 0.1 s)
    _run(physics, 1.4)
    s = next(c for c in physics.cube_states() if c.name == name)
    assert s.position[2] == pytest.approx(_rest_z(task), abs=2e-3)
    assert np.linalg.norm(np.array(s.position[:2]) - (x, y)) < 0.01
    assert s.speed < 0.02


def test_a_cube_placed_on_another_stacks(physics, loaded):
    task = loaded.profile.task
    bottom, top = task.cubes[1], task.cubes[0]
    below = np.array(task.cube_position(bottom))
    physics.place_cube(top.name, below + [0, 0, 0.3])
    _run(physics, 0.15)  # falling at about 1.5 m/s when it is picked up and set on the other
    assert next(c for c in physics.cube_states() if c.name == top.name).speed > 1.0
    physics.place_cube(top.name, below + [0, 0, task.cube_size + 0.002])
    assert next(c for c in physics.cube_states() if c.name == top.name).speed == 0.0  # at rest
    _run(physics, 1.5)
    pos = _positions(physics)
    assert pos[top.name][2] == pytest.approx(_rest_z(task) + task.cube_size, abs=2e-3)
    assert np.linalg.norm(pos[top.name][:2] - below[:2]) < 2e-3
    assert np.linalg.norm(pos[bottom.name] - below) < 1e-3  # the bottom one did not budge


def test_reset_cubes_puts_every_cube_back_at_rest(physics, loaded):
    task = loaded.profile.task
    x, y = task.target.xy
    for i, cube in enumerate(task.cubes):  # scattered: one tumbling in the air, the others stacked
        physics.place_cube(cube.name, (x, y, _rest_z(task) + 0.1 * (i + 1)), quat_about_z(0.3 * i + 0.2).tolist())
    _run(physics, 0.3)
    assert any(np.linalg.norm(_positions(physics)[c.name] - task.cube_position(c)) > 0.05 for c in task.cubes)
    physics.reset_cubes()
    for cube in task.cubes:
        body = physics.cubes[cube.name]
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=physics.cid)
        lin, ang = p.getBaseVelocity(body, physicsClientId=physics.cid)
        assert np.array(pos) == pytest.approx(task.cube_position(cube), abs=1e-9)
        assert abs(np.dot(orn, quat_about_z(cube.yaw))) == pytest.approx(1.0, abs=1e-9)
        assert np.linalg.norm(lin) == 0 and np.linalg.norm(ang) == 0
    _run(physics, 0.5)
    for cube in task.cubes:
        assert np.linalg.norm(_positions(physics)[cube.name] - task.cube_position(cube)) < 1e-3
    poses = physics.cube_poses()
    assert sorted(poses) == sorted(f"cube:{c.name}" for c in task.cubes)


# --- the hand -------------------------------------------------------------------------------------
def test_hand_bodies_follow_the_arm_and_the_gripper(physics, world, loaded):
    hand = physics.hand
    assert hand.fingers == ["left", "right"]
    assert hand.finger_bodies("left") and hand.finger_bodies("right")
    g = loaded.profile.gripper
    q = np.array(loaded.profile.arm.home) + [0.3, -0.2, 0.25, 0.4, -0.5, 0.6]
    command = g.command_min + 0.6 * (g.command_max - g.command_min)
    before = {part.body: p.getBasePositionAndOrientation(part.body, physicsClientId=physics.cid)[0]
              for part in hand.parts}
    assert physics.advance(physics.t + 0.05, q, command) > 0
    world.set_arm(q)
    world.set_gripper(command)
    for part in hand.parts:
        link = p.getLinkState(world.robot, part.link, computeForwardKinematics=True, physicsClientId=world.cid)
        want_pos, want_orn = p.multiplyTransforms(link[0], link[1], part.offset, part.offset_q)
        pos, orn = p.getBasePositionAndOrientation(part.body, physicsClientId=physics.cid)
        assert np.array(pos) == pytest.approx(want_pos, abs=1e-6), part.link
        assert abs(np.dot(orn, want_orn)) == pytest.approx(1.0, abs=1e-6), part.link
        assert np.linalg.norm(np.subtract(pos, before[part.body])) > 0.01, part.link  # it did move
        # The same shape in the same place: the two worlds' bounding boxes share a centre.
        ours = np.array(p.getAABB(part.body, physicsClientId=physics.cid)).mean(axis=0)
        twins = np.array(p.getAABB(world.robot, part.link, physicsClientId=world.cid)).mean(axis=0)
        if len(p.getCollisionShapeData(world.robot, part.link, physicsClientId=world.cid)) == 1:
            assert ours == pytest.approx(twins, abs=5e-4), part.link


def test_the_hand_pushes_a_cube_it_is_moved_into(physics, world, loaded):
    task = loaded.profile.task
    g = loaded.profile.gripper
    kin = ArmKinematics(world)
    cube = task.cubes[1]
    c = np.array(task.cube_position(cube))
    inward = -c[:2] / np.linalg.norm(c[:2])  # towards the base
    start = c + [*(0.09 * inward), 0.02]
    path = [start + s * (c + [0, 0, 0.02] - start) for s in np.linspace(0, 1, 11)]
    qs, seed = [], kin.home
    for point in [start + [0, 0, 0.08], *path]:
        res = kin.solve(point, approach=DOWN, seed=seed)
        assert res.position_error < 1e-3 and res.angle_error < 1e-2
        qs.append(seed := res.q)
    # Shut (not closing) above the start, then down beside the cube, then across through it.
    _run(physics, 0.3, None, g.command_max)
    _run(physics, 0.5, None, g.command_max, q_to=qs[0])
    _run(physics, 0.5, qs[0], g.command_max, q_to=qs[1])
    _run(physics, 3.0, qs[1], g.command_max)  # long enough for a resting body to fall asleep
    assert np.linalg.norm(_positions(physics)[cube.name] - c) < 1e-3  # not touched yet
    for a, b in zip(qs[1:-1], qs[2:], strict=True):
        _run(physics, 0.1, a, g.command_max, q_to=b)
    _run(physics, 0.5, qs[-1], g.command_max)
    moved = _positions(physics)[cube.name] - c
    assert np.linalg.norm(moved[:2]) > 0.02
    assert np.dot(moved[:2], -inward) > 0.02  # pushed the way the hand went
    assert physics.grasp.held is None


# --- the clock ---------------------------------------------------------------------------------------
@pytest.fixture
def fresh(loaded):
    physics = TaskPhysics(loaded)
    yield physics
    physics.close()


def test_advance_steps_at_240_hz(fresh, loaded):
    q, g = loaded.profile.arm.home, loaded.profile.gripper.command_min
    fresh.busy = lambda: True  # never idle here: this is about the clock
    assert fresh.advance(3.0, q, g) == 0  # the first call sets the clock
    assert fresh.t == 3.0 and fresh.steps == 0
    assert fresh.advance(3.0 + 0.05 + 1e-9, q, g) == 12
    assert fresh.steps == 12
    assert fresh.t == pytest.approx(3.05, abs=1e-9)
    assert fresh.advance(fresh.t - 0.01, q, g) == 0  # a clock going back does not step
    # The pipeline's 500 Hz for one simulated second: 240 steps, the remainder carried over.
    t0, n0 = fresh.t, fresh.steps
    taken = [fresh.advance(t0 + k / 500, q, g) for k in range(1, 501)]
    assert set(taken) <= {0, 1}
    assert sum(taken) == fresh.steps - n0
    assert abs(sum(taken) - PHYSICS_HZ) <= 1
    assert fresh.t == pytest.approx(t0 + 1.0, abs=1.0 / PHYSICS_HZ + 1e-9)
    assert fresh.t <= t0 + 1.0 + 1e-9  # never ahead of the pipeline


def test_advance_caps_catch_up_after_a_long_gap(fresh, loaded):
    fresh.busy = lambda: True  # never idle here: this is about the clock
    q, g = loaded.profile.arm.home, loaded.profile.gripper.command_min
    fresh.advance(0.0, q, g)
    assert fresh.advance(5.0, q, g) == MAX_CATCH_UP_STEPS
    assert fresh.steps == MAX_CATCH_UP_STEPS
    assert fresh.t == pytest.approx(5.0, abs=1e-9)  # jumped ahead: not 4.9 s behind
    assert fresh.advance(5.0 + 1.0 / PHYSICS_HZ + 1e-6, q, g) == 1
    # Just under the cap is replayed in full.
    t = fresh.t
    assert fresh.advance(t + (MAX_CATCH_UP_STEPS - 1 + 1e-3) / PHYSICS_HZ, q, g) == MAX_CATCH_UP_STEPS - 1


def test_a_call_one_physics_step_later_takes_exactly_one_step(fresh, loaded):
    fresh.busy = lambda: True  # never idle here: this is about the clock
    q, g = loaded.profile.arm.home, loaded.profile.gripper.command_min
    fresh.advance(0.0, q, g)
    taken = [fresh.advance(k / PHYSICS_HZ, q, g) for k in range(1, 241)]
    assert sum(taken) == 240
    assert taken == [1] * 240


def test_nothing_to_move_skips_the_steps_but_keeps_the_clock(fresh, loaded):
    task = loaded.profile.task
    q, g = loaded.profile.arm.home, loaded.profile.gripper.command_min
    fresh.advance(0.0, q, g)
    fresh.advance(0.5, q, g)  # the cubes settle: still, none held, the hand at home far away
    steps = fresh.steps
    for k in range(1, 241):
        fresh.advance(0.5 + k / 240, q, g)
    assert fresh.steps == steps and fresh.idle_steps >= 239
    assert fresh.t == pytest.approx(1.5, abs=1.0 / PHYSICS_HZ + 1e-9)
    # A cube put in the air must fall: stepping resumes at once.
    fresh.place_cube(task.cubes[0].name, (*task.target.xy, task.table.top_z + 0.2))
    fresh.advance(2.5, q, g)
    landed = dict((c.name, c) for c in fresh.cube_states())[task.cubes[0].name]
    assert landed.position[2] < task.table.top_z + 0.2 - 0.05


def test_the_hand_near_a_cube_is_never_idle(fresh, loaded):
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    try:
        kin = ArmKinematics(world)
        cube = loaded.profile.task.cubes[1]
        near = kin.solve(np.array(loaded.profile.task.cube_position(cube)) + [0, 0, 0.12], approach=DOWN,
                         seed=kin.home)
        g = loaded.profile.gripper.command_min
        for k in range(241):
            fresh.advance(k / 240, near.q, g)
        steps = fresh.steps
        for k in range(241, 361):
            fresh.advance(k / 240, near.q, g)
        assert fresh.steps - steps == 120  # 12 cm above a cube: within the hand's reach, stepped
    finally:
        world.close()
