"""A built-in trajectory (trajectories.py) played as a tracker: `script:NAME`, a stand-in hand
that needs no device, for the pipeline's tests and the benchmark."""

from __future__ import annotations

import time

import numpy as np

from telesim_gui.core.devices.driver import DriverContext, Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.scripts.trajectories import SCRIPTS, SOURCE_RATE_HZ, corrupt
from telesim_gui.core.devices.sources import outward_direction
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.twin.transforms import quat_multiply


class ScriptedSource(PoseSource):
    """A script played as a tracker: a new sample every 1/90 s of `clock()` since connect()."""

    SCHEME, TITLE, SIMULATED = "script", "Scripted hand", True
    PARAMS = (Param("name", default="figure8", where="arg", choices=tuple(SCRIPTS),
                    help="built-in trajectory"),)

    @classmethod
    def create(cls, values, context: DriverContext):
        p, q = context.home_tcp
        return cls(values["name"], p, q, outward_direction(context.profile.model.base.xyz, p))

    def __init__(self, name: str, origin_position, origin_orientation, outward, clock=time.monotonic):
        if name not in SCRIPTS:
            raise ValueError(f"unknown script '{name}' (use one of {', '.join(SCRIPTS)})")
        super().__init__(f"script:{name}")
        self.script = SCRIPTS[name](np.asarray(outward, dtype=float))
        self.origin_p = np.asarray(origin_position, dtype=float)
        self.origin_q = np.asarray(origin_orientation, dtype=float)
        self.clock = clock
        self.start: float | None = None
        self._index = -1
        self._sample: PoseSample | None = None

    def connect(self) -> None:
        self.start = self.clock()
        self._set_state("connected")

    def close(self) -> None:
        # A closed source hands out nothing: the pipeline must never steer from a dead device.
        self.start = None
        self._sample = None
        self._index = -1
        self._set_state("disconnected")

    def sample_at(self, index: int) -> PoseSample:
        t = index / SOURCE_RATE_HZ
        pose = self.script.pose(t)
        position = self.origin_p + pose.offset
        orientation = quat_multiply(pose.rotation, self.origin_q)
        position, orientation = corrupt(position, orientation, pose.garbage)
        return PoseSample(t=t, position=position, orientation=orientation, grip=pose.grip, engage=pose.engage,
                          valid=pose.valid, frame="robot", received=self.start + t)

    def clean_target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Where the script means the hand to be at time t (no noise, no teleports)."""
        pose = self.script.pose(t)
        offset = pose.clean_offset if pose.clean_offset is not None else pose.offset
        rotation = pose.clean_rotation if pose.clean_rotation is not None else pose.rotation
        return self.origin_p + offset, quat_multiply(rotation, self.origin_q)

    def wait_for_sample(self, after: PoseSample | None, timeout: float) -> bool:
        """A played script knows when its next sample is due: sleep until then (or timeout)."""
        if self.start is None:
            time.sleep(max(timeout, 0.0))
            return False
        if self.latest() is not after:
            return True
        index = int((self.clock() - self.start) * SOURCE_RATE_HZ)
        wait = self.start + (index + 1) / SOURCE_RATE_HZ - self.clock()
        if wait > timeout:
            time.sleep(max(timeout, 0.0))
            return False
        time.sleep(max(wait, 0.0))
        return self.latest() is not after

    def latest(self) -> PoseSample | None:
        if self.start is None:
            return None
        index = int((self.clock() - self.start) * SOURCE_RATE_HZ)
        if index != self._index:
            self._index = index
            self._sample = self.sample_at(index)
            self._publish(self._sample)
        return self._sample
