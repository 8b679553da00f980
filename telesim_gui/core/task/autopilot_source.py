"""The autopilot as a live pose source (`--source autopilot`, or the window's Autopilot button):
the same TowerAutopilot as the headless run, speaking at 90 Hz in real time from its own thread.

It plans on a twin world of its own and reads the cubes from the task's physics and the arm
from the pipeline, as an operator watching the robot would. It is a stand-in for a person, and
says so in its name.
"""

from __future__ import annotations

import threading
import time

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.motion.sample import PoseSample
from telesim_gui.core.task.headless import SAMPLE_HZ, build_autopilot
from telesim_gui.core.task.task_twin import TaskTwin


class AutopilotSource(PoseSource):
    def __init__(self, loaded: LoadedProfile, task: TaskTwin, arm_q, allowed=lambda: True, bound=lambda: True):
        """`allowed()`: the pipeline may be driven now; `bound()`: its clutch holds the hand."""
        super().__init__("autopilot (scripted operator)")
        self.loaded, self.task, self.arm_q = loaded, task, arm_q
        self.allowed, self.bound = allowed, bound
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.pilot = None
        self._world = None

    def connect(self) -> None:
        self._reset()
        self.pilot, self._world = build_autopilot(self.loaded, self.task, self.task.tcp_pose(),
                                                  self.task.reset_cubes, self.arm_q)
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="autopilot", daemon=True)
        self._thread.start()
        self._set_state("connected")

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        if self._world is not None:
            self._world.close()
            self._world = None
        self._set_state("disconnected")

    def _run(self) -> None:
        start = time.monotonic()
        k = 0
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                # Stamped with the machine's monotonic clock, as every live device here is.
                state = self.pilot.update(now, self.task.tcp_pose(), allowed=self.allowed(), bound=self.bound())
                self._publish(PoseSample(t=now, position=state.hand[0].copy(), orientation=state.hand[1].copy(),
                                         grip=state.grip, engage=state.engage, frame="robot", received=now))
                k += 1
                self._stop.wait(max(start + k / SAMPLE_HZ - time.monotonic(), 0.0))
        except Exception as exc:  # noqa: BLE001 - the panel shows why the autopilot stopped
            self._set_state("error", f"the autopilot stopped: {type(exc).__name__}: {exc}")
