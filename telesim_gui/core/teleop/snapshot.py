"""What the pipeline's process tells the window, 60 times a second, in one picklable message."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from telesim_gui.core.devices.gripper_output import GripperStatus
from telesim_gui.core.devices.pose_source import SourceStatus
from telesim_gui.core.devices.robot_output import OutputStatus
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.teleop.controller import TeleopController
from telesim_gui.core.teleop.live_recording import RecordingStatus
from telesim_gui.core.teleop.status import PipelineStatus


@dataclass(frozen=True)
class Snapshot:
    command: JointCommand | None
    status: PipelineStatus
    target: tuple | None
    operator_enabled: bool
    estopped: bool
    source_name: str
    source_status: SourceStatus
    source_is_virtual: bool
    virtual_pose: tuple[np.ndarray, np.ndarray]
    virtual_grip: float
    virtual_engage: bool
    robot_name: str
    robot_status: OutputStatus
    robot_simulated: bool
    robot_joints: np.ndarray | None
    gripper_name: str
    robot_spec: str
    gripper_spec: str
    recording: RecordingStatus
    gripper_status: GripperStatus
    telemetry_total: int
    telemetry_t: np.ndarray
    telemetry: dict[str, np.ndarray]
    cubes: dict  # "cube:NAME" -> (position, orientation), from the task's physics
    held_cube: str | None
    finger_stop: float | None  # the gripper command where the held cube stopped the fingers
    task_events_total: int
    task_events: list  # TaskEvents detected since the last snapshot
    estop_seen: int = 0  # the window's E-stop trip count the process has acted on
    source_spec: str = "virtual"  # what the window asked for (reconnected after a restart)
    virtual_assist: bool = False
    assist_events_total: int = 0
    assist_events: list = field(default_factory=list)  # AssistEvents since the last snapshot


def take(c: TeleopController, telemetry_seen: int, task_seen: int = 0, assist_seen: int = 0) -> Snapshot:
    total, t, values = c.telemetry.since(telemetry_seen)
    task_total, task_events = c.task.events_since(task_seen)
    assist_total, assist_events = c.assist.events_since(assist_seen)
    return Snapshot(
        command=c.latest.get(), status=c.status(), target=c.target, operator_enabled=c.operator_enabled,
        estopped=c.estop.latched, source_name=c.source_name, source_status=c.source_status(),
        source_is_virtual=c.source_is_virtual, virtual_pose=c.virtual.pose(), virtual_grip=c.virtual.grip,
        virtual_engage=c.virtual.engage, virtual_assist=c.virtual.assist, robot_name=c.robot_output.name, robot_status=c.robot_output.status(),
        robot_simulated=c.robot_output.simulated, robot_joints=c.robot_output.reported_joints(),
        gripper_name=c.gripper_output.name, robot_spec=c.robot_spec, gripper_spec=c.gripper_spec,
        recording=c.recording_status(),
        gripper_status=c.gripper_output.status(),
        telemetry_total=total, telemetry_t=t, telemetry=values, cubes=c.task.cube_poses(), held_cube=c.task.held, finger_stop=c.task.finger_stop(),
        task_events_total=task_total, task_events=task_events, estop_seen=c.estop.seen,
        source_spec=c.source_spec, assist_events_total=assist_total, assist_events=assist_events)
