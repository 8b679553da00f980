"""The driver conformance suite: subclass one of these in a pytest file of the plug-in's own,
name the driver by its spec, and every check is inherited (docs/plugins.md).

    from telesim_gui.testing.conformance import PoseSourceConformance

    class TestCircle(PoseSourceConformance):
        SPEC = "circle?radius=0.05"
"""

from telesim_gui.testing.conformance.base import DriverConformance
from telesim_gui.testing.conformance.camera import CameraConformance
from telesim_gui.testing.conformance.context import driver_context, home_tcp
from telesim_gui.testing.conformance.gripper import GripperConformance
from telesim_gui.testing.conformance.output_link import OutputLinkConformance
from telesim_gui.testing.conformance.pose_source import PoseSourceConformance
from telesim_gui.testing.conformance.robot_output import RobotOutputConformance
from telesim_gui.testing.conformance.samples import sample_problems
from telesim_gui.testing.conformance.waiting import returns_within, wait_until

__all__ = ["CameraConformance", "DriverConformance", "GripperConformance", "OutputLinkConformance", "PoseSourceConformance",
           "RobotOutputConformance", "driver_context", "home_tcp", "returns_within", "sample_problems",
           "wait_until"]
