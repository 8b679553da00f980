"""Where released commands go: the robot output — through RobotSync when it is a real robot —
and the gripper. One object so the window's session and a headless `run` feed robots alike.

The twin never runs ahead of a real robot that is not being commanded. Whenever a cycle's
command does not reach the robot — the E-stop stopped the output, it is reconnecting, or it
streams only while engaged (servoJ) and the arm is disengaged — the twin takes the robot's
measured joints instead of braking on its own, so after an E-stop reset, a disengage while
moving or a reconnect the twin is where the robot is. And the first command after engaging is
checked against the robot: more than START_TOLERANCE_RAD apart on any joint and nothing is sent
(the twin starts again from the robot). From there the safety filter ramps the motion in from
rest at the acceleration caps. GELLO refuses to start more than 0.8 rad apart and steps at most
0.05 rad; with the twin re-synced every cycle it is not commanded, a start can be held to the
step itself.
"""

from __future__ import annotations

import time

import numpy as np

from telesim_gui.core.devices.gripper_output import GripperOutput
from telesim_gui.core.devices.robot_output import RobotOutput
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.rig.robot_sync import RobotSync

START_TOLERANCE_RAD = 0.05  # the first engaged command may be at most this far from the robot


class RobotFeed:
    def __init__(self, pipeline, robot: RobotOutput, gripper: GripperOutput, gate=None):
        """`gate()`: False while nothing may leave (the E-stop), asked again right before each
        send: a trip that lands while this cycle is being judged still stops its command."""
        self.pipeline = pipeline
        self.gate = gate or (lambda: True)
        self.robot, self.gripper = robot, gripper
        self.sync: RobotSync | None = None
        self._was_engaged = False
        self._link_down = False
        self.set_robot(robot)

    def set_robot(self, robot: RobotOutput) -> None:
        """On the pipeline's thread (or before it runs)."""
        self.robot = robot
        profile = self.pipeline.profile
        self.sync = None if robot.simulated else RobotSync(
            profile.arm.joint_names, profile.outputs.divergence_rad, profile.outputs.divergence_s)
        self.pipeline.robot_hold = self.sync.reason if self.sync else ""
        self._was_engaged = False

    def __call__(self, cmd: JointCommand) -> None:
        send = True
        if self.sync is not None:
            send = self._check_real(cmd, time.monotonic())
        if send and self.gate():
            self.robot.send(cmd)
        else:
            self.robot.withhold()  # a driver that streams on its own lets go of the last command
        # The pipeline already holds the gripper unless the command tracks; a held arm's
        # gripper gets the same held command, and only once the robot itself may move.
        if (send or self.sync is None) and self.gate():
            self.gripper.send(cmd.gripper, cmd.t)

    def follow_stopped(self, cmd: JointCommand) -> None:
        """Latched by the E-stop: nothing is sent; the twin takes the robot's measured joints."""
        self._was_engaged = False
        if self.sync is None:
            return
        now = time.monotonic()
        self.sync.observe(self.robot.reported_state())
        q_real = self.sync.fresh_joints(now)
        if q_real is not None:
            self.pipeline.adopt(q_real)

    def _check_real(self, cmd: JointCommand, now: float) -> bool:
        pl, sync = self.pipeline, self.sync
        if not self.robot.delivering:
            # The link is down (reconnecting, the robot's own stop): a hold like any other, so the
            # clutch lets go, the twin stays with the robot, and a fresh engage is needed after.
            pl.robot_hold = f"{self.robot.name} is {self.robot.status().state}: holding"
            sync.observe(self.robot.reported_state())
            if (q_real := sync.fresh_joints(now)) is not None:
                pl.adopt(q_real)
            self._was_engaged, self._link_down = False, True
            return False
        if self._link_down:
            # Back: the arm may have gone on to its last command meanwhile, so the twin starts
            # again from what the robot reports from now on (settled, then adopted).
            self._link_down = False
            sync.restart(now, "the link to the robot came back: re-syncing with the robot")
        verdict = sync.check(cmd.q, self.robot.reported_state(), now)
        pl.robot_hold = verdict.hold
        if verdict.adopt is not None and (why := pl.adopt(verdict.adopt)):
            sync.refused(why)
            pl.robot_hold = why
        send = verdict.send and not pl.robot_hold
        starting = cmd.engaged and not self._was_engaged
        self._was_engaged = cmd.engaged
        if send and starting and (why := self._start_gap(cmd, now)):
            sync.refused(why)
            pl.robot_hold = why
            return False
        delivered = send and self.robot.delivering and (cmd.engaged or self.robot.STREAMS_HOLDS)
        if not delivered and not cmd.engaged and not pl.robot_hold:
            q_real = sync.fresh_joints(now)
            if q_real is not None:
                pl.adopt(q_real)  # the robot is not commanded: the twin is where it is
        return send

    def _start_gap(self, cmd: JointCommand, now: float) -> str:
        q_real = self.sync.fresh_joints(now)
        if q_real is None:
            return "no fresh joint states from the robot: holding"
        gap = np.abs(np.asarray(cmd.q, float) - q_real)
        worst = int(np.argmax(gap))
        if gap[worst] <= START_TOLERANCE_RAD:
            return ""
        return (f"the twin started {np.degrees(gap[worst]):.1f}° from the robot at {self.sync.names[worst]}: "
                "holding; the twin starts again from the robot")
