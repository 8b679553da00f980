"""Does the recorder keep up with a full-rate session? `telesim-gui bench-recorder`

Feeds a SessionRecorder what a 500 Hz session hands it — each cycle a new pose sample (the worst
case: a 500 Hz tracker, not 90 Hz), the target, the command and the timing — for `--seconds` of
session time, paced at `--speed` × real time (0: as fast as the loop goes), and prints what was
received, written and dropped, the deepest the queue got, what a record() call cost the caller,
and the file's size. At --speed 1 it is a real session's load; above it, the margin.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from telesim_gui.core.messages.command import GripperCommand, JointCommand
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.messages.timing import StageTimes
from telesim_gui.core.motion.runner import SWITCH_INTERVAL_S
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import PipelineTap

JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint")


def bench_recorder(path: Path, seconds: float = 600.0, rate_hz: float = 500.0, speed: float = 0.0) -> dict:
    sys.setswitchinterval(SWITCH_INTERVAL_S)  # as the pipeline's runner sets it
    recorder = SessionRecorder(path, {"source": "recorder_bench"})
    tap = PipelineTap(recorder, JOINTS)
    times = StageTimes(2e-5, 3e-4, 6e-5, 4e-4)
    gripper = GripperCommand(20.0, 80.0)
    cycles = int(seconds * rate_hz)
    took = np.empty(cycles)
    deepest = 0
    wall0 = time.perf_counter()
    for k in range(cycles):
        t = k / rate_hz
        if speed > 0 and k % 50 == 0:
            ahead = t / speed - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(ahead)
        s, c = np.sin(t), np.cos(t)
        position = np.array([0.3 + 0.1 * s, 0.1 * c, 0.25])
        orientation = np.array([0.0, 0.0, np.sin(t / 2), np.cos(t / 2)])
        sample = PoseSample(t=t, position=position, orientation=orientation, grip=0.5, engage=True,
                            received=wall0 + t)
        cmd = JointCommand(t, np.full(6, s), True, gripper, "" if k % 1000 else "the table: holding")
        began = time.perf_counter()
        tap.cycle(cmd, sample, (position + 0.01, orientation), times)
        took[k] = time.perf_counter() - began
        if k % 500 == 0:
            deepest = max(deepest, recorder.queued)
    fed = time.perf_counter() - wall0
    recorder.close(timeout=600.0)
    total = recorder.totals()
    return {"session_s": seconds, "rate_hz": rate_hz, "speed": speed or "max", "wall_s": round(fed, 1),
            "close_s": round(time.perf_counter() - wall0 - fed, 2), "received": total.received,
            "written": total.written, "dropped": total.dropped, "deepest_queue": deepest,
            "record_call_us": {"median": round(float(np.median(took)) * 1e6, 1),
                               "p99": round(float(np.percentile(took, 99)) * 1e6, 1),
                               "max": round(float(took.max()) * 1e6, 1)},
            "file_mb": round(path.stat().st_size / 1e6, 2), "error": recorder.error}

