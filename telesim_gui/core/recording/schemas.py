"""The JSON schemas of the recording's channels, as written into the MCAP file.

Foxglove's well-known schemas (foxglove.PoseInFrame, foxglove.FrameTransforms, foxglove.Log) keep
Foxglove's names and fields so its panels understand the file; where a channel carries more than
the well-known schema has (a pose sample's grip and clutch button), the extra fields are declared
beside Foxglove's — a JSON reader that does not know them ignores them. The telesim.* schemas are
this project's own; each is described in channels.py.
"""

from __future__ import annotations

import json
from typing import Any

_TIME = {
    "type": "object",
    "title": "time",
    "properties": {"sec": {"type": "integer", "minimum": 0},
                   "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
}
_VECTOR3 = {"type": "object", "properties": {k: {"type": "number"} for k in ("x", "y", "z")},
            "required": ["x", "y", "z"]}
_QUATERNION = {"type": "object", "properties": {k: {"type": "number"} for k in ("x", "y", "z", "w")},
               "required": ["x", "y", "z", "w"]}
_POSE = {"type": "object", "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
         "required": ["position", "orientation"]}


def _object(title: str, properties: dict[str, Any], description: str,
            required: tuple[str, ...] = ()) -> dict[str, Any]:
    schema = {"title": title, "description": description, "type": "object", "properties": properties}
    if required:  # Foxglove's well-known schemas say which fields every message has
        schema["required"] = list(required)
    return schema


POSE_IN_FRAME = _object("foxglove.PoseInFrame", {
    "timestamp": _TIME,
    "frame_id": {"type": "string"},
    "pose": _POSE,
}, "A timestamped pose in a named coordinate frame", ("timestamp", "frame_id", "pose"))

# A tracker sample: foxglove.PoseInFrame plus what the pipeline reads besides the pose.
POSE_SAMPLE = _object("foxglove.PoseInFrame", {
    **POSE_IN_FRAME["properties"],
    "t": {"type": "number", "description": "the sender's monotonic time, s"},
    "received": {"type": "number", "description": "this process's monotonic arrival time, s"},
    "grip": {"type": "number", "description": "0 open … 1 closed"},
    "engage": {"type": "boolean", "description": "the clutch button"},
    "valid": {"type": "boolean", "description": "tracking is good"},
}, "A tracked device's sample: pose in frame_id, with grip, clutch button and tracking state",
   ("timestamp", "frame_id", "pose"))

_FRAME_TRANSFORM = _object("foxglove.FrameTransform", {
    "timestamp": _TIME,
    "parent_frame_id": {"type": "string"},
    "child_frame_id": {"type": "string"},
    "translation": _VECTOR3,
    "rotation": _QUATERNION,
}, "A transform between two reference frames in 3D space",
   ("timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"))

FRAME_TRANSFORMS = _object("foxglove.FrameTransforms", {
    "transforms": {"type": "array", "items": _FRAME_TRANSFORM},
}, "An array of FrameTransform messages", ("transforms",))

LOG = _object("foxglove.Log", {
    "timestamp": _TIME,
    "level": {"type": "integer", "description": "0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal",
              "oneOf": [{"const": n, "title": t} for n, t in
                        enumerate(("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"))]},
    "message": {"type": "string"},
    "name": {"type": "string", "description": "who said it: pipeline or study"},
    "file": {"type": "string"},
    "line": {"type": "integer", "minimum": 0},
}, "A log message", ("timestamp", "level", "message", "name", "file", "line"))

# A camera's picture (camera_channel.py): Foxglove's own fields, then what the feed adds.
COMPRESSED_IMAGE = _object("foxglove.CompressedImage", {
    "timestamp": _TIME,
    "frame_id": {"type": "string", "description": "the camera's label"},
    "data": {"type": "string", "contentEncoding": "base64", "description": "the compressed picture"},
    "format": {"type": "string", "description": "jpeg"},
    "seq": {"type": "integer", "minimum": 0, "description": "the camera's frame number on its connection"},
    "width": {"type": "integer", "minimum": 0, "description": "pixels"},
    "height": {"type": "integer", "minimum": 0, "description": "pixels"},
}, "A compressed image", ("timestamp", "frame_id", "data", "format"))

JOINT_COMMAND = _object("telesim.JointCommand", {
    "t": {"type": "number", "description": "pipeline time at release, s"},
    "joint_names": {"type": "array", "items": {"type": "string"}},
    "positions": {"type": "array", "items": {"type": "number"}, "description": "rad or m, per joint"},
    "engaged": {"type": "boolean"},
    "gripper": {"type": "object", "properties": {"position": {"type": "number"},
                                                 "force_limit_pct": {"type": "number"}}},
    "hold_reason": {"type": "string", "description": "empty while the command tracks the target"},
}, "One joint command as released by the safety pipeline")

ROBOT_STATE = _object("telesim.RobotState", {
    "t": {"type": "number", "description": "pipeline time when read, s"},
    "joint_names": {"type": "array", "items": {"type": "string"}},
    "positions": {"type": "array", "items": {"type": "number"}, "description": "rad or m, as the robot reports"},
    "output": {"type": "string", "description": "the robot output that reported them"},
}, "Joint positions the robot (or the simulated one) reports")

GRIPPER_STATE = _object("telesim.GripperState", {
    "t": {"type": "number", "description": "pipeline time when read, s"},
    "state": {"type": "string", "description": "connected, stopped, error or disconnected"},
    "position": {"type": ["number", "null"], "description": "profile's command units"},
    "load_pct": {"type": ["number", "null"], "description": "% of the gripper's maximum force"},
    "gripper": {"type": "string"},
}, "What the gripper reports: position and load")

ASSIST_STATE = _object("telesim.AssistState", {
    "t": {"type": "number", "description": "pipeline time, s"},
    "mode": {"type": "string", "description": "direct, assisted_grasp or blend"},
    "active": {"type": "boolean", "description": "the pose sent on is not the operator's own"},
    "goal": {"type": "string", "description": "the cube (or tower) helped towards, or the one predicted"},
    "confidence": {"type": "number", "description": "the goal predictor's, 0 … 1"},
    "weight": {"type": "number", "description": "the twin's share of the target, 0 … 1"},
    "phase": {"type": "string", "description": "planning, lining up, descending, …, blending, fading"},
    "note": {"type": "string", "description": "why it last ended or did not start"},
    "received": {"type": "number", "description": "the operator sample's monotonic arrival time, s"},
}, "What the twin does for the operator in one cycle")

PIPELINE_TIMING = _object("telesim.PipelineTiming", {
    "t": {"type": "number", "description": "pipeline time, s"},
    "cycle_s": {"type": "number", "description": "time inside step(), s"},
    "input_s": {"type": "number"},
    "ik_s": {"type": "number"},
    "safety_s": {"type": "number"},
}, "Seconds spent in one pipeline cycle and its stages")

STUDY_EVENT = _object("telesim.StudyEvent", {
    "event_id": {"type": "integer"},
    "session_id": {"type": "string"},
    "participant_id": {"type": "string"},
    "condition": {"type": "string"},
    "robot": {"type": "string"},
    "controller": {"type": "string"},
    "phase": {"type": "string"},
    "event": {"type": "string", "description": "pick, place, drop, collapse, tower, reset, note, phase_*"},
    "t_s": {"type": "number", "description": "seconds since the start of its phase"},
    "wall_time": {"type": "string", "description": "ISO 8601 with the time zone"},
    "source": {"type": "string", "description": "manual or auto"},
    "cube": {"type": "string"},
    "tower_index": {"type": ["integer", "null"]},
    "note": {"type": "string"},
    "undone": {"type": "boolean"},
    "supersedes": {"type": ["integer", "null"]},  # an experimenter's correction: the event it replaces
    "reason": {"type": "string"},  # and why
}, "One logged study event (the columns of events.csv)")


def schema_bytes(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema, separators=(",", ":")).encode()
