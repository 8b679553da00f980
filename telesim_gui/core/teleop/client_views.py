"""Read-only views on the pipeline's process for the panels: the same names as the in-process
controller's devices (controller.virtual, .robot_output, .gripper_output, .source, .estop), read
from the newest snapshot; the few actions are requests, fired and forgotten."""

from __future__ import annotations

from telesim_gui.core.teleop import requests as rq


class EStopView:
    def __init__(self, client):
        self._client = client

    @property
    def latched(self) -> bool:
        return self._client.estop_latched


class VirtualView:
    def __init__(self, client):
        self._client = client

    def _do(self, action: str, *args) -> None:
        self._client._send(rq.Virtual(action, args))

    def nudge(self, translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0)) -> None:
        self._do("nudge", tuple(map(float, translation)), tuple(map(float, rotation)))

    def move_to(self, position) -> None:
        self._do("move_to", tuple(float(v) for v in position))

    def set_pose(self, position, orientation) -> None:
        self._do("set_pose", tuple(map(float, position)), tuple(map(float, orientation)))

    def set_grip(self, grip: float) -> None:
        self._do("set_grip", float(grip))

    def set_engage(self, on: bool) -> None:
        self._do("set_engage", bool(on))

    def set_assist(self, held: bool) -> None:
        """The assist input: True while the window's assist key is held down."""
        self._do("set_assist", bool(held))

    def pose(self):
        snap = self._client.snapshot
        return snap.virtual_pose if snap else None  # None until the process has said anything

    @property
    def grip(self) -> float:
        return self._client.snapshot.virtual_grip if self._client.snapshot else 0.0

    @property
    def engage(self) -> bool:
        return self._client.snapshot.virtual_engage if self._client.snapshot else False

    @property
    def assist(self) -> bool:
        return self._client.snapshot.virtual_assist if self._client.snapshot else False


class OutputView:
    def __init__(self, client, kind: str):
        self._client, self._kind = client, kind  # kind: "robot" or "gripper"

    @property
    def name(self) -> str:
        snap = self._client.snapshot
        return getattr(snap, f"{self._kind}_name") if snap else f"{self._kind} output"

    @property
    def simulated(self) -> bool:
        snap = self._client.snapshot
        return bool(snap.robot_simulated) if snap and self._kind == "robot" else True

    def status(self):
        return self._client.output_status(self._kind)

    def reported_joints(self):
        snap = self._client.snapshot
        return snap.robot_joints if snap and self._kind == "robot" else None


class SourceView:
    def __init__(self, client):
        self._client = client

    @property
    def name(self) -> str:
        return self._client.source_name

    def status(self):
        return self._client.source_status()
