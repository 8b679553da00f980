"""The contract of a robot output (core/devices/robot_output.py), as the pipeline and the E-stop
rely on it: send() takes a command while connected and delivers nothing once stopped or closed;
reported joints, if any, are the profile's joints with the time they were measured."""

from __future__ import annotations

import time

import numpy as np

from telesim_gui.core.devices.robot_output import OutputStatus, RobotOutput
from telesim_gui.core.messages.command import GripperCommand, JointCommand
from telesim_gui.testing.conformance.base import DISCONNECTED
from telesim_gui.testing.conformance.output_link import OutputLinkConformance
from telesim_gui.testing.conformance.waiting import returns_within


class RobotOutputConformance(OutputLinkConformance):
    KIND = "output"
    BASE = RobotOutput

    def hold_command(self, output: RobotOutput, t: float) -> JointCommand:
        """The most harmless command: stay where the robot says it is (else at home), disengaged."""
        profile = self.context().profile
        state = output.reported_state()
        q = np.array(state[0] if state is not None else profile.arm.home, dtype=float)
        gripper = GripperCommand(profile.gripper.command_min, 50.0)
        return JointCommand(t=t, q=q, engaged=False, gripper=gripper, hold_reason="conformance: hold")

    def send(self, output: RobotOutput, t: float) -> None:
        command = self.hold_command(output, t)
        returns_within(lambda: output.send(command), self.WAIT_S, "send()")

    def assert_reported_state_is_well_formed(self, output: RobotOutput) -> None:
        state = output.reported_state()
        if state is None:
            return
        q, measured = state
        dof = self.context().profile.dof
        q = np.asarray(q)
        assert q.shape == (dof,) and np.all(np.isfinite(q)), f"reported joints {q}: not {dof} finite values"
        assert isinstance(measured, float) and measured <= time.monotonic(), (
            f"reported at {measured}: not a time.monotonic() that has passed")

    # --- the checks ---

    def test_before_connect_it_delivers_nothing(self):
        output = self.open()
        assert isinstance(output.status(), OutputStatus) and output.status().state == DISCONNECTED
        assert not output.delivering and isinstance(output.simulated, bool)
        self.assert_reported_state_is_well_formed(output)
        self.send(output, 0.0)
        assert output.status().sent == 0, "a command was delivered before connect()"

    def test_connected_it_takes_commands_and_reports_sensibly(self):
        output = self.open()
        self.connect(output)
        self.settle(output)
        for k in range(5):
            self.send(output, 0.002 * k)
        assert output.status().sent == 5, output.status()
        self.assert_reported_state_is_well_formed(output)
        returns_within(output.withhold, self.WAIT_S, "withhold()")  # a hold: forget the target

    def test_nothing_is_delivered_once_stopped_or_closed(self):
        output = self.open()
        self.connect(output)
        self.settle(output)
        self.send(output, 0.0)
        self.stop_from_another_thread(output)
        sent = output.status().sent
        for k in range(3):
            self.send(output, 0.002 * (k + 1))
        assert output.status().sent == sent, "commands were delivered after stop()"
        returns_within(output.withhold, self.WAIT_S, "withhold() while stopped")
        returns_within(output.close, self.WAIT_S, "close()")
        self.send(output, 0.01)
        assert output.status().sent == sent, "commands were delivered after close()"
        assert output.status().state == DISCONNECTED
