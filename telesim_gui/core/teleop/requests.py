"""Typed requests from the window to the pipeline's process (or to an in-process controller).

Each is a frozen dataclass, pickled across the pipe and dispatched by its type
(TeleopController.handle); nothing names an attribute path. Replies are (ok, value or message).
The E-stop is not among them: it has a path of its own that no request can delay
(core/teleop/estop.py, core/teleop/host.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class UseSource:
    """Drive from a pose source spec ("virtual", "udp://…", "script:NAME", "autopilot", …).
    The autopilot moves a real robot only with allow_real_robot (the window asks first)."""

    spec: str
    allow_real_robot: bool = False


@dataclass(frozen=True)
class UseOutput:
    """Send the arm's commands to a robot output spec ("twin", "ros://…", "ur-rtde://…")."""

    spec: str


@dataclass(frozen=True)
class UseGripper:
    spec: str


@dataclass(frozen=True)
class StartRecording:
    """Reply: the path recorded to."""

    path: str
    metadata: dict = field(default_factory=dict)


@dataclass(frozen=True)
class StopRecording:
    """Reply: the recording's summary ("" if none ran)."""


@dataclass(frozen=True)
class SetEngaged:
    """The window's Engage toggle (the gate on the device's own engage)."""

    on: bool


@dataclass(frozen=True)
class Post:
    """A pipeline command (core/teleop/commands.py: GoHome, CalibrateOrigin, ApplyLimits, …)."""

    command: object


@dataclass(frozen=True)
class ResetCubes:
    pass


@dataclass(frozen=True)
class PlaceCube:
    """Put one cube somewhere in the twin's task scene (a test or a demo sets up a scene)."""

    name: str
    position: tuple
    orientation: tuple = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class RecordStudyEvent:
    """`t`: the pipeline's time of the event, stamped by the process on arrival, so an event
    queued behind a recording's start is recorded when it happened, not when its turn came.
    `logged_monotonic`: time.monotonic() when the window logged it. The clock is the system's
    (one for every process), so the process puts the event at that instant on its own axis,
    not at its arrival, which a loaded machine delays by tenths of a second."""

    event: object
    t: float | None = None
    logged_monotonic: float | None = None


@dataclass(frozen=True)
class ResetEStop:
    """Un-latch, if no trip came after the one the window saw (`seq`: the trip counter then;
    None in-process). The arm stays still until engaged again."""

    seq: int | None = None


@dataclass(frozen=True)
class CycleTimes:
    """Reply: the newest `last` cycle times (s), all kept if None."""

    last: int | None = None


@dataclass(frozen=True)
class Virtual:
    """Drive the virtual controller: `action` is one of VIRTUAL_ACTIONS, `args` its arguments."""

    action: str
    args: tuple = ()


VIRTUAL_ACTIONS = ("nudge", "move_to", "set_pose", "set_grip", "set_engage", "set_assist")

# Requests that may take long (a device opening, a file closing): the process applies them on a
# thread of their own, so a hung network share or driver cannot hold up an engage or a reset.
SLOW = (UseSource, UseOutput, UseGripper, StartRecording, StopRecording)
# Kept in order with the recordings' start and stop (so the event logged right after a phase
# starts lands in that phase's recording): stamped on arrival, then applied on the same thread.
IN_ORDER_WITH_SLOW = (RecordStudyEvent,)
