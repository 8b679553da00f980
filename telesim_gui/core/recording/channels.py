"""The channels of a session recording: topic, schema, fields and units, and how each value is
turned into a JSON message and back.

Every message is JSON (message encoding `json`). Its MCAP log time is the recording's start
(Unix epoch, ns; also in the `recording` metadata record as `start_ns`) plus the session time
`t` the recorder was handed: for `run`, pipeline time since the runner started; for
`autopilot`, simulated time. A NaN or infinity (a tracker's garbage sample) is written as null. Positions are metres, angles radians (the gripper in the
profile's command units), durations seconds, quaternions x, y, z, w. Foxglove `timestamp`
fields equal the log time.

/pose/sample  foxglove.PoseInFrame (+ extras) — every new sample the pipeline read from its
              source. frame_id: the sample's frame (`robot`: the robot's base frame, `steamvr`);
              pose; and t (sender's monotonic time, s), received (this process's monotonic
              arrival time, s), grip (0 open … 1 closed), engage (clutch button), valid (tracking).
/pose/target  foxglove.PoseInFrame — the filtered, clutched TCP target while engaged, each cycle
              it changes. frame_id `robot_base`.
/command      telesim.JointCommand — every released command: t (pipeline time, s), joint_names,
              positions (rad, or m for prismatic joints), engaged, gripper {position (profile
              units), force_limit_pct (%)}, hold_reason ("" while tracking).
/pipeline/timing  telesim.PipelineTiming — per cycle: t, cycle_s (inside step()), input_s, ik_s,
              safety_s (s).
/log          foxglove.Log — hold reasons as they change (name `pipeline`; level 3 warning when a
              hold starts, 2 info when tracking resumes with an empty message) and study notes
              (name `study`, level 2).
/study/event  telesim.StudyEvent — every logged study event: the StudyEvent fields of
              core/study/records.py (t_s: seconds since its phase began; wall_time ISO 8601).
/robot/state  telesim.RobotState — the joints the robot output reports (the simulated robot's
              too), each cycle they change and every 20th cycle when they do not (a still robot is
              seen still, and a replay plots it): t, joint_names, positions, output (its name).
/gripper/state  telesim.GripperState — what the gripper reports, when it changes (at most 50 times
              a second) and every 20th cycle when it does not: t, state, position (profile units),
              load_pct, gripper (its name).
/task/cubes   foxglove.FrameTransforms — the task twin's cubes: one transform per cube,
              parent `world`, child `cube:NAME`, translation (m), rotation.
/assist/state  telesim.AssistState — what the twin does for the operator (docs/assistance.md):
              every cycle while a mode other than direct is set, and once when the recording starts
              or the mode becomes direct (so the file says the mode): t, mode, active, goal (the cube
              or `tower` it helps towards, or the one predicted), confidence, weight (the twin's share
              of the target, 0 … 1), phase, note (why it last ended or did not start), received (the
              operator sample's monotonic arrival time, s).
/camera/<label>/compressed  foxglove.CompressedImage — a camera's JPEG pictures, a channel per
              camera registered when its first picture is written (camera_channel.py says the
              fields and the clock); not in CHANNELS, whose channels every recording has.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from telesim_gui.core.messages.command import GripperCommand, JointCommand
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.recording import schemas
from telesim_gui.core.study.records import StudyEvent

SAMPLE, TARGET, COMMAND, TIMING, LOG, STUDY_EVENT, CUBES = (
    "/pose/sample", "/pose/target", "/command", "/pipeline/timing", "/log", "/study/event", "/task/cubes")
ROBOT_STATE, GRIPPER_STATE, ASSIST_STATE = "/robot/state", "/gripper/state", "/assist/state"
TARGET_FRAME = "robot_base"
LOG_INFO, LOG_WARNING = 2, 3


# --- what the reader hands back where the pipeline has no type of its own ----------------------
@dataclass(frozen=True)
class TargetPose:
    t: float
    position: np.ndarray
    orientation: np.ndarray


@dataclass(frozen=True)
class RecordedCommand:
    t: float
    joint_names: tuple[str, ...]
    q: np.ndarray
    engaged: bool
    gripper: GripperCommand
    hold_reason: str


@dataclass(frozen=True)
class CycleTiming:
    t: float
    cycle_s: float
    input_s: float = 0.0
    ik_s: float = 0.0
    safety_s: float = 0.0


@dataclass(frozen=True)
class LogLine:
    t: float
    level: int
    name: str
    message: str


@dataclass(frozen=True)
class CubePoses:
    t: float
    poses: dict[str, tuple[tuple[float, ...], tuple[float, ...]]]  # cube:NAME -> (position, x y z w)


@dataclass(frozen=True)
class RobotState:
    t: float
    joint_names: tuple[str, ...]
    positions: np.ndarray
    output: str


@dataclass(frozen=True)
class GripperState:
    t: float
    state: str
    position: float | None
    load_pct: float | None
    gripper: str


@dataclass(frozen=True)
class AssistValue:
    """The assistant's state in one cycle (core/task/assist/assisted_source.py's AssistState)."""

    t: float
    mode: str
    active: bool
    goal: str
    confidence: float
    weight: float
    phase: str
    note: str
    received: float


@dataclass(frozen=True)
class CommandValue:
    """A released command as handed to the recorder: the joint names travel with it once."""

    command: JointCommand
    joint_names: tuple[str, ...]


# --- encoding (on the recorder's thread) --------------------------------------------------------
def _stamp(log_ns: int) -> dict[str, int]:
    return {"sec": log_ns // 1_000_000_000, "nsec": log_ns % 1_000_000_000}


def _floats(v) -> list[float]:
    # tolist() turns a whole array into Python floats at once: the writer's hot path.
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


def _xyz(v) -> dict[str, float]:
    x, y, z = _floats(v)
    return {"x": x, "y": y, "z": z}


def _xyzw(q) -> dict[str, float]:
    x, y, z, w = _floats(q)
    return {"x": x, "y": y, "z": z, "w": w}


def _encode_sample(s: PoseSample, log_ns: int) -> dict[str, Any]:
    return {"timestamp": _stamp(log_ns), "frame_id": s.frame,
            "pose": {"position": _xyz(s.position), "orientation": _xyzw(s.orientation)},
            "t": s.t, "received": s.received, "grip": float(s.grip), "engage": bool(s.engage),
            "valid": bool(s.valid)}


def _encode_target(target: TargetPose, log_ns: int) -> dict[str, Any]:
    return {"timestamp": _stamp(log_ns), "frame_id": TARGET_FRAME,
            "pose": {"position": _xyz(target.position), "orientation": _xyzw(target.orientation)}}


def _encode_command(value: CommandValue, _log_ns: int) -> dict[str, Any]:
    c = value.command
    return {"t": c.t, "joint_names": list(value.joint_names), "positions": _floats(c.q),
            "engaged": bool(c.engaged),
            "gripper": {"position": float(c.gripper.position), "force_limit_pct": float(c.gripper.force_limit_pct)},
            "hold_reason": c.hold_reason}


def _encode_robot(r: RobotState, _log_ns: int) -> dict[str, Any]:
    return {"t": r.t, "joint_names": list(r.joint_names), "positions": _floats(r.positions), "output": r.output}


def _encode_gripper(g: GripperState, _log_ns: int) -> dict[str, Any]:
    return asdict(g)


def _encode_assist(a: AssistValue, _log_ns: int) -> dict[str, Any]:
    return asdict(a)


def _encode_timing(timing: CycleTiming, _log_ns: int) -> dict[str, Any]:
    return asdict(timing)


def _encode_log(line: LogLine, log_ns: int) -> dict[str, Any]:
    return {"timestamp": _stamp(log_ns), "level": line.level, "message": line.message, "name": line.name,
            "file": "", "line": 0}


def _encode_event(event: StudyEvent, _log_ns: int) -> dict[str, Any]:
    return asdict(event)


def _encode_cubes(cubes: CubePoses, log_ns: int) -> dict[str, Any]:
    stamp = _stamp(log_ns)
    return {"transforms": [{"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": name,
                            "translation": _xyz(p), "rotation": _xyzw(q)}
                           for name, (p, q) in cubes.poses.items()]}


def json_safe(value: Any) -> Any:
    """`value` with every NaN or infinity replaced by None: JSON has no NaN, and Foxglove's
    parser refuses a message holding one (a tracker's garbage sample may)."""
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


# --- decoding (the reader) ----------------------------------------------------------------------
def _p(d) -> np.ndarray:
    return np.array([d["x"], d["y"], d["z"]], float)  # a null (written for NaN) reads back as NaN


def _q(d) -> np.ndarray:
    return np.array([d["x"], d["y"], d["z"], d["w"]], float)


def _decode_sample(m: dict[str, Any]) -> PoseSample:
    return PoseSample(t=m["t"], position=_p(m["pose"]["position"]), orientation=_q(m["pose"]["orientation"]),
                      grip=np.nan if m["grip"] is None else m["grip"], engage=m["engage"], valid=m["valid"], frame=m["frame_id"],
                      received=m["received"])


def _decode_target(m: dict[str, Any], t: float) -> TargetPose:
    return TargetPose(t, _p(m["pose"]["position"]), _q(m["pose"]["orientation"]))


def _decode_command(m: dict[str, Any]) -> RecordedCommand:
    g = m["gripper"]
    return RecordedCommand(m["t"], tuple(m["joint_names"]), np.array(m["positions"], float), m["engaged"],
                           GripperCommand(g["position"], g["force_limit_pct"]), m["hold_reason"])


def _decode_cubes(m: dict[str, Any], t: float) -> CubePoses:
    return CubePoses(t, {tr["child_frame_id"]: (tuple(_p(tr["translation"])), tuple(_q(tr["rotation"])))
                         for tr in m["transforms"]})


@dataclass(frozen=True)
class Channel:
    topic: str
    schema: dict[str, Any]
    encode: Callable[[Any, int], dict[str, Any]]
    decode: Callable[[dict[str, Any], float], Any]  # (message, session time) -> typed value


CHANNELS: dict[str, Channel] = {c.topic: c for c in (
    Channel(SAMPLE, schemas.POSE_SAMPLE, _encode_sample, lambda m, t: _decode_sample(m)),
    Channel(TARGET, schemas.POSE_IN_FRAME, _encode_target, _decode_target),
    Channel(COMMAND, schemas.JOINT_COMMAND, _encode_command, lambda m, t: _decode_command(m)),
    Channel(TIMING, schemas.PIPELINE_TIMING, _encode_timing, lambda m, t: CycleTiming(**m)),
    Channel(LOG, schemas.LOG, _encode_log, lambda m, t: LogLine(t, m["level"], m["name"], m["message"])),
    Channel(STUDY_EVENT, schemas.STUDY_EVENT, _encode_event, lambda m, t: StudyEvent(**m)),
    Channel(CUBES, schemas.FRAME_TRANSFORMS, _encode_cubes, _decode_cubes),
    Channel(ROBOT_STATE, schemas.ROBOT_STATE, _encode_robot,
            lambda m, t: RobotState(m["t"], tuple(m["joint_names"]), np.array(m["positions"], float), m["output"])),
    Channel(GRIPPER_STATE, schemas.GRIPPER_STATE, _encode_gripper, lambda m, t: GripperState(**m)),
    Channel(ASSIST_STATE, schemas.ASSIST_STATE, _encode_assist, lambda m, t: AssistValue(**m)),
)}
