"""What a well-formed PoseSample is, as the pipeline reads one (core/messages/sample.py): a
finite position in metres, a unit quaternion (x, y, z, w), grip 0…1, the frame the source says,
and a `received` time on this process's time.monotonic() (staleness is judged from it)."""

from __future__ import annotations

import math

import numpy as np

from telesim_gui.core.messages.sample import PoseSample

UNIT_TOLERANCE = 1e-3  # float32 poses (OpenVR) normalise to about 1e-7; this leaves room, not slack


def sample_problems(sample: object, frame: str, since: float, now: float) -> list[str]:
    """One line per thing wrong with `sample`, taken between `since` and `now` (monotonic)."""
    if not isinstance(sample, PoseSample):
        return [f"latest() gave a {type(sample).__name__}, not a PoseSample"]
    problems = []
    position, orientation = np.asarray(sample.position), np.asarray(sample.orientation)
    if position.shape != (3,) or orientation.shape != (4,):
        return [f"position {position.shape} and orientation {orientation.shape} must be (3,) and (4,)"]
    if sample.valid:  # an invalid sample (tracking lost) may carry anything; the pipeline drops it
        if not np.all(np.isfinite(position)):
            problems.append(f"position {position} is not finite")
        norm = float(np.linalg.norm(orientation))
        if not (math.isfinite(norm) and abs(norm - 1.0) <= UNIT_TOLERANCE):
            problems.append(f"orientation {orientation} is not a unit quaternion (norm {norm:.6f})")
    if not (isinstance(sample.grip, int | float) and 0.0 <= sample.grip <= 1.0):
        problems.append(f"grip {sample.grip!r} is not in 0…1")
    for name in ("engage", "valid"):
        if not isinstance(getattr(sample, name), bool | np.bool_):
            problems.append(f"{name} {getattr(sample, name)!r} is not a bool")
    if sample.frame != frame:
        problems.append(f"frame {sample.frame!r}, expected {frame!r}")
    if not since <= sample.received <= now:
        problems.append(f"received {sample.received} is not this process's time.monotonic() of its "
                        f"arrival (between {since} and {now})")
    if sample.measured is not None and not sample.measured <= sample.received:
        problems.append(f"measured {sample.measured} is after received {sample.received}")
    if not math.isfinite(sample.t):
        problems.append(f"t {sample.t} is not finite")
    return problems
