"""Keeping a real robot and its twin together.

The twin plans from its own joint state, so a real robot must never be sent the twin's idea of
where it is: a UR3 powered up elsewhere would be driven straight to the twin's home. So a real
robot gets no command until it has said where it is, and the twin then starts from there. While
it follows, the robot is compared with the command; if any joint stays further than the profile's
`divergence_rad` for `divergence_s` (lag while moving is not divergence), the arm holds: no
command is sent, the twin takes the robot's measured position again, and once the robot has been
still for `divergence_s` streaming resumes from there and the operator engages again. The same
happens when the joint states stop coming.

Joint states age from when they were measured (RobotOutput.reported_state), not from when they
were read: a value a driver still holds is not fresh again each cycle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

STALE_S = 0.5  # joint states older than this are no joint states
STILL_RAD = 2e-3  # a robot that moved less than this over divergence_s is at rest

State = Literal["waiting", "settling", "following"]


@dataclass(frozen=True)
class SyncVerdict:
    send: bool  # deliver this command to the robot
    adopt: np.ndarray | None  # the twin should start from these joints (at rest)
    hold: str  # why the arm may not move, or ""


class RobotSync:
    def __init__(self, joint_names, divergence_rad: float, divergence_s: float):
        self.names = list(joint_names)
        self.divergence_rad = divergence_rad
        self.divergence_s = divergence_s
        self.state: State = "waiting"
        self.reason = "waiting for the robot's joint states"
        self._diverged_since: float | None = None
        self._still_ref: tuple[float, np.ndarray] | None = None
        self._last_real: tuple[float, np.ndarray] | None = None
        self._not_before = -np.inf  # measurements older than this are not where the robot is now

    def check(self, q_command, reported, now: float) -> SyncVerdict:
        """One cycle: the command about to go out, what the robot reports — (joints, measured at)
        as RobotOutput.reported_state() gives, or None — and the time (time.monotonic()).
        Runs on the pipeline's thread."""
        self.observe(reported)
        if self._last_real is None or now - self._last_real[0] > STALE_S:
            if self.state == "following":
                self._hold("no joint states from the robot: holding until they come back")
            elif self.state == "settling":
                self.state, self._still_ref = "waiting", None
            return SyncVerdict(False, None, self.reason)
        q_real = self._last_real[1]  # the newest measurement, fresh enough
        if self.state == "waiting":
            self.state, self._still_ref = "settling", (now, q_real)
            return SyncVerdict(False, q_real, self.reason)
        if self.state == "settling":
            t_ref, q_ref = self._still_ref
            if np.max(np.abs(q_real - q_ref)) > STILL_RAD:
                self._still_ref = (now, q_real)  # still moving: wait from here
            elif now - t_ref >= self.divergence_s:
                self.state, self.reason, self._diverged_since = "following", "", None
                return SyncVerdict(False, q_real, "")  # the next command starts from here
            return SyncVerdict(False, q_real, self.reason)
        gap = np.abs(np.asarray(q_command, dtype=float) - q_real)
        worst = int(np.argmax(gap))
        if gap[worst] <= self.divergence_rad:
            self._diverged_since = None
            return SyncVerdict(True, None, "")
        if self._diverged_since is None:
            self._diverged_since = now
        if now - self._diverged_since < self.divergence_s:
            return SyncVerdict(True, None, "")
        self._hold(f"the robot is {np.degrees(gap[worst]):.0f}° from the twin at {self.names[worst]}: "
                   "holding; the twin starts again from the robot")
        self.state, self._still_ref = "settling", (now, q_real)
        return SyncVerdict(False, q_real, self.reason)

    def observe(self, reported) -> None:
        """Take in what the robot reports, (joints, measured at) or None; bad values are none."""
        if reported is None:
            return
        q_real, measured = np.asarray(reported[0], dtype=float), float(reported[1])
        if not np.all(np.isfinite(q_real)) or q_real.shape != (len(self.names),):
            return
        if measured < self._not_before:
            return  # from before the link came back: the robot may have moved on since
        if self._last_real is None or measured >= self._last_real[0]:
            self._last_real = (measured, q_real)

    def fresh_joints(self, now: float) -> np.ndarray | None:
        """The robot's newest measured joints if fresh, else None."""
        if self._last_real is None or now - self._last_real[0] > STALE_S:
            return None
        return self._last_real[1]

    def restart(self, now: float, why: str) -> None:
        """Start over from the robot's next measurement after `now` (a link that came back: what
        was heard before it went down is not where the arm went meanwhile)."""
        self._hold(why)
        self._last_real, self._not_before = None, now

    def refused(self, why: str) -> None:
        """The twin could not start from the robot (outside the limits): wait, saying why."""
        self._hold(why)

    def _hold(self, reason: str) -> None:
        self.reason = reason
        self.state = "waiting"
        self._diverged_since = None
        self._still_ref = None
