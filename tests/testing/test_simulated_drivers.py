"""The conformance suite against the built-in drivers that need nothing: the scripted hand, the
simulated robot and the simulated gripper. Each class inherits every check."""

from __future__ import annotations

from telesim_gui.testing.conformance import (
    GripperConformance,
    PoseSourceConformance,
    RobotOutputConformance,
)


class TestScriptedHand(PoseSourceConformance):
    SPEC = "script:figure8"
    # The suite found that a closed script still handed out poses; close() now forgets them.


class TestSimulatedRobot(RobotOutputConformance):
    SPEC = "twin"


class TestSimulatedGripper(GripperConformance):
    SPEC = "sim"
