"""The task's physics: cubes that fall, slide, stack and topple, pushed and carried by the hand.

One PyBullet client of its own (never the twin's kinematic one, which the pipeline resets many
times a cycle), stepped at a fixed 240 Hz in simulated time: `advance(t, q, gripper)` steps until
the physics clock reaches t, so the same code runs in real time beside the pipeline and faster
than real time in a headless autopilot session.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.task.grasp import GraspAssist
from telesim_gui.core.task.hand import HandBodies
from telesim_gui.core.twin.bullet import p, quiet
from telesim_gui.core.twin.scene import TaskScene
from telesim_gui.core.twin.world import TwinWorld

PHYSICS_HZ = 240.0
SOLVER_ITERATIONS = 50  # a 3-cube stack settles without creep at this many
MAX_CATCH_UP_STEPS = 24  # after a stall, jump ahead rather than replay 100 ms in one call


@dataclass(frozen=True)
class CubeState:
    name: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    speed: float  # m/s
    spin: float  # rad/s
    held: bool


class TaskPhysics:
    def __init__(self, loaded: LoadedProfile):
        self.profile = loaded.profile
        # Forward kinematics only; with true cylinders so the hand's shapes copy whole (Baxter's
        # finger pads, wrist and palm are cylinders).
        self.kin = TwinWorld(loaded.profile, loaded.urdf_path, implicit_cylinders=True)
        self.cid = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        p.setPhysicsEngineParameter(fixedTimeStep=1.0 / PHYSICS_HZ, numSolverIterations=SOLVER_ITERATIONS,
                                    physicsClientId=self.cid)
        self.scene = TaskScene(self.cid, loaded.profile)
        self.cubes = self.scene.cube_bodies()
        for body in self.cubes.values():
            # A still cube must wake when the hand's static bodies are moved into it; and without
            # friction anchors a resting cube creeps ~14 µm/s (measured), 8 mm over a task phase.
            p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, frictionAnchor=1,
                             rollingFriction=1e-4, spinningFriction=1e-4, physicsClientId=self.cid)
        with quiet():  # meshes PyBullet cannot reload warn per shape; they are left out
            self.hand = HandBodies(self.kin, self.cid)
        self.rate = PHYSICS_HZ
        self.grasp = GraspAssist(self)
        self.t: float | None = None
        self.steps = 0
        self._q = np.array(loaded.profile.arm.home, float)
        self._gripper = loaded.profile.gripper.command_min
        self.hand.follow(self._q, self._gripper)

    # --- stepping -------------------------------------------------------------------------------
    def advance(self, t: float, q, gripper_command: float) -> int:
        """Step the physics up to time t (s) with the arm at q and the gripper commanded as given.
        Returns the number of physics steps taken."""
        self._q, self._gripper = np.asarray(q, float), float(gripper_command)
        if self.t is None:
            self.t = t
            return 0
        dt = 1.0 / PHYSICS_HZ
        due = int((t - self.t) * PHYSICS_HZ + 1e-6)  # the clock's round-off must not lose a step
        if due <= 0:
            return 0
        if due > MAX_CATCH_UP_STEPS:
            self.t = t - MAX_CATCH_UP_STEPS * dt
            due = MAX_CATCH_UP_STEPS
        for _ in range(due):
            self.step()
        return due

    @property
    def arm_q(self) -> np.ndarray:
        """The arm as the last advance() set it."""
        return self._q

    def step(self) -> None:
        self.hand.follow(self._q, self._gripper)
        self.grasp.update(self._gripper)
        p.stepSimulation(physicsClientId=self.cid)
        self.steps += 1
        self.t = (self.t or 0.0) + 1.0 / PHYSICS_HZ

    # --- the cubes --------------------------------------------------------------------------------
    def cube_states(self) -> list[CubeState]:
        out = []
        for name, body in self.cubes.items():
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
            lin, ang = p.getBaseVelocity(body, physicsClientId=self.cid)
            out.append(CubeState(name, tuple(pos), tuple(orn), float(np.linalg.norm(lin)),
                                 float(np.linalg.norm(ang)), self.grasp.held == name))
        return out

    def cube_poses(self) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
        """Object name (cube:NAME, as the renderer knows it) → (position, orientation)."""
        return {f"cube:{c.name}": (c.position, c.orientation) for c in self.cube_states()}

    def reset_cubes(self) -> None:
        self.grasp.let_go()
        self.scene.reset_cubes()

    def place_cube(self, name: str, position, orientation=(0, 0, 0, 1)) -> None:
        """Put a cube somewhere at rest (tests, and an experimenter's 'cube fell off' fix)."""
        body = self.cubes[name]
        if self.grasp.held == name:
            self.grasp.let_go()
        p.resetBasePositionAndOrientation(body, list(position), list(orientation), physicsClientId=self.cid)
        p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.cid)

    def close(self) -> None:
        if self.cid is not None and p.isConnected(self.cid):
            p.disconnect(self.cid)
        self.cid = None
        self.kin.close()


def tcp_pose_of(physics: TaskPhysics) -> tuple[np.ndarray, np.ndarray]:
    """The TCP where the hand was last moved (the arm of the last advance())."""
    arm = physics.profile.arm
    state = p.getLinkState(physics.kin.robot, physics.kin.link_index[arm.tcp_link], physicsClientId=physics.kin.cid)
    pos, orn = p.multiplyTransforms(state[4], state[5], arm.tcp_offset.xyz, _offset_q(arm))
    return np.array(pos), np.array(orn)


def _offset_q(arm) -> list[float]:
    from telesim_gui.core.twin.transforms import quat_from_rpy

    return quat_from_rpy(arm.tcp_offset.rpy).tolist()
