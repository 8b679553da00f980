"""The contract of a gripper output (core/devices/gripper_output.py), as the pipeline and the
window rely on it: send() takes a command while connected; status() reports a position in the
profile's command units and a load in % of the gripper's force, or None for what it cannot tell;
apply_settings() takes the profile's gripper section while running."""

from __future__ import annotations

import math
from typing import ClassVar

from telesim_gui.core.devices.gripper_output import GripperOutput, GripperStatus
from telesim_gui.core.messages.command import GripperCommand
from telesim_gui.testing.conformance.base import DISCONNECTED
from telesim_gui.testing.conformance.output_link import OutputLinkConformance
from telesim_gui.testing.conformance.waiting import returns_within, wait_until

SLACK = 0.05  # of the command range: a reading may pass an end by a little (noise, calibration)


class GripperConformance(OutputLinkConformance):
    KIND = "gripper"
    BASE = GripperOutput
    # It reports where its fingers are once connected and commanded (the window's gripper plot
    # and the task's grasp need it); False for a device whose stand-in reports nothing.
    REPORTS_POSITION: ClassVar[bool] = True

    def command(self, closed: float, force: float = 50.0) -> GripperCommand:
        """`closed` 0 (open) … 1 (closed) of the profile's command range."""
        g = self.context().profile.gripper
        return GripperCommand(g.command_min + closed * (g.command_max - g.command_min), force)

    def send(self, gripper: GripperOutput, closed: float, t: float) -> None:
        command = self.command(closed)
        returns_within(lambda: gripper.send(command, t), self.WAIT_S, "send()")

    def status_problems(self, status: GripperStatus) -> list[str]:
        g = self.context().profile.gripper
        span = g.command_max - g.command_min
        low, high = min(g.command_min, g.command_max) - SLACK * abs(span), max(g.command_min, g.command_max) + SLACK * abs(span)
        problems = []
        if status.position is not None and not (math.isfinite(status.position) and low <= status.position <= high):
            problems.append(f"position {status.position} is outside the command range {g.command_min}…{g.command_max}")
        if status.load_pct is not None and not (math.isfinite(status.load_pct) and status.load_pct >= 0.0):
            problems.append(f"load {status.load_pct} % is not a finite share of the force")
        return problems

    # --- the checks ---

    def test_before_connect_it_reports_nothing_and_takes_nothing(self):
        gripper = self.open()
        status = gripper.status()
        assert isinstance(status, GripperStatus) and status.state == DISCONNECTED and not gripper.delivering
        assert not self.status_problems(status), self.status_problems(status)
        self.send(gripper, 0.5, 0.0)  # dropped, not raised

    def test_connected_it_takes_commands_and_reports_its_position(self):
        gripper = self.open()
        self.connect(gripper)
        self.settle(gripper)
        t = [0.0]

        def poke() -> None:
            t[0] += 0.01
            self.send(gripper, 0.3, t[0])

        if self.REPORTS_POSITION:
            reported = wait_until(lambda: gripper.status().position is not None, self.WAIT_S, poke=poke)
            assert reported, f"no position {self.WAIT_S:.0f} s after connect(): {gripper.status()}"
        else:
            poke()
        status = gripper.status()
        assert not self.status_problems(status), "; ".join(self.status_problems(status))
        returns_within(lambda: gripper.apply_settings(self.context().profile.gripper), self.WAIT_S,
                       "apply_settings()")
