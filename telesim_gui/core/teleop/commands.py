"""Typed commands from the window to the pipeline's thread, applied between two cycles."""

from __future__ import annotations

from dataclasses import dataclass, field

from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.study.protocol import Assistance


@dataclass(frozen=True)
class SetEngaged:
    """The window's engage toggle: gates the device's button (and drives the virtual one)."""

    on: bool


@dataclass(frozen=True)
class GoHome:
    """Drive to the home pose at the caps, checked, while disengaged."""


@dataclass(frozen=True)
class ResetEStop:
    """Un-latch the E-stop; the arm stays still until the user engages again."""


@dataclass(frozen=True)
class ApplyLimits:
    """New joint limits, caps, planes, workspace and gripper limits for the running pipeline."""

    profile: RobotProfile


@dataclass(frozen=True)
class CalibrateOrigin:
    """Re-centre the virtual controller on the TCP, as a user re-centres in VR."""


@dataclass(frozen=True)
class SourceChanged:
    """Another device drives now: its clock and its pose have nothing to do with the last one's,
    so the guard and the filter start afresh (a virtual controller's timestamps are the machine's
    uptime, a replay's start at zero: the new device's samples would all be "time backwards")."""


@dataclass(frozen=True)
class SwapOutputs:
    """A new robot output and/or gripper (already connected; None keeps the current one),
    swapped between two cycles so no command is half-sent to the old one. In-process only: the
    window asks for a spec (use_output / use_gripper), the pipeline's process builds the driver."""

    robot: object = None  # RobotOutput
    robot_spec: str = ""
    gripper: object = None  # GripperOutput
    gripper_spec: str = ""


@dataclass(frozen=True)
class SetAssistance:
    """How the twin helps from now on (docs/assistance.md, "In the window"): the mode and its
    parameters, as a protocol's condition gives them. Refused while the clutch holds a hand: the
    mode changes only while disengaged. The assistant is built on the caller's thread (it has a
    twin world of its own), then swapped in between two cycles; `direct` unwraps the source."""

    settings: Assistance = field(default_factory=Assistance)


# Commands whose handling takes long enough (a twin world built) to go on the pipeline's process's
# slow-request thread, never the thread an engage or an E-stop reset is answered on.
SLOW_COMMANDS = (SetAssistance,)
