"""The assisted_grasp mode: with the assist input held near a cube (or, holding one, near the
tower's top), the twin takes the final approach and hands back on the lift.

It starts only when all of these hold in one sample: the assist input is held, and was let go
since the last attempt (one press, one attempt: an input still held after a hand-back starts
nothing); the operator is engaged, the clutch holds the hand and nothing stops the arm; and
- the hand is empty and the TCP is within `reach_m` of a free cube's centre (the nearest wins),
- or the hand holds a cube within `reach_m` of where it would rest on the tower.

Then it plans (approach.py; live on a worker thread, meanwhile the operator's own pose goes out)
and plays the plan from the current TCP target: line up above the cube, descend, close, lift
(or: over the tower, set down, open, retreat). It ends — the wrapper re-binding so the hand
does not jump — when the plan is done, when the input is let go, on a disengage, a hold or the
E-stop (in the same sample), or when the arm does not arrive (the safety filter held it).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future

import numpy as np

from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.assist.approach import Approach, Plan, Planning, grasp_plan, place_plan
from telesim_gui.core.task.assist.modes import Proposal
from telesim_gui.core.task.assist.targets import TOWER, TaskTargets

Pose = tuple[np.ndarray, np.ndarray]


class GraspAssist:
    def __init__(self, settings: Assistance, targets: TaskTargets, planning: Planning,
                 tcp: Callable[[], Pose], arm_q: Callable[[], np.ndarray]):
        self.settings, self.targets, self.planning = settings, targets, planning
        self.tcp, self.arm_q = tcp, arm_q
        self.armed = True  # the input was let go since the last attempt
        self.goal = ""
        self._plan: Future | None = None
        self._approach: Approach | None = None
        self._planned_at: np.ndarray | None = None  # where the TCP was when the plan was asked for

    @property
    def active(self) -> bool:
        return self._approach is not None

    def step(self, t: float, operator_tcp: Pose | None, last_tcp: Pose | None, last_grip: float,
             assist: bool, why: str) -> Proposal:
        """One operator sample. `why`: what forbids assisting now ("" if nothing)."""
        if not assist:
            self.armed = True
        stop = why or ("" if assist else "the assist input was let go")
        if stop:
            return self.stop(stop)
        if self._approach is not None:
            return self._play(t)
        if self._plan is not None:
            return self._adopt(t, last_tcp, last_grip)
        if not self.armed:
            return Proposal(False)
        job = self._job_in_reach()
        if job is None:
            return Proposal(False)
        self.armed = False
        self._plan = self.planning.submit(job)
        return self._adopt(t, last_tcp, last_grip)  # planned at once when not threaded

    def stop(self, why: str) -> Proposal:
        """Assistance ends now (or the plan under way is dropped)."""
        was = self._approach is not None
        if self._plan is not None:
            self._plan.cancel()  # still queued: never run; running: its answer is not used
        self._plan, self._approach = None, None
        return Proposal(False, note=why if was else "")

    def _job_in_reach(self) -> Callable[[], Plan] | None:
        """The plan to make for what is within reach now (snapshots taken here, on the loop)."""
        reach, approach_m = self.settings.reach_m, self.settings.approach_m
        planner, q = self.targets.planner, np.array(self.arm_q(), float)
        tcp = self.tcp()
        self._planned_at = np.array(tcp[0], float)
        held = self.targets.held()
        if held is not None:
            centre, _ = self.targets.place_centre()
            if np.linalg.norm(self.targets.cube(held)[0] - centre) > reach:
                return None
            release = self.targets.place_pose(tcp)
            self.goal = TOWER
            return lambda: place_plan(planner, q, release, approach_m, TOWER)
        near = [(float(np.linalg.norm(pose[0] - tcp[0])), name, pose)
                for name, pose in self.targets.free_cubes().items()]
        near = [entry for entry in near if entry[0] <= reach]
        if not near:
            return None
        _, name, cube = min(near, key=lambda entry: entry[0])
        centre, _ = self.targets.place_centre()
        self.goal = name
        return lambda: grasp_plan(planner, q, name, cube, centre, approach_m)

    def _adopt(self, t: float, last_tcp: Pose, last_grip: float) -> Proposal:
        if not self._plan.done():
            return Proposal(False, goal=self.goal, phase="planning")
        future, self._plan = self._plan, None
        try:
            plan = future.result()
        except Exception as exc:  # noqa: BLE001 - a planner failure refuses this attempt, said why
            return Proposal(False, goal=self.goal, note=f"no assist: planning failed ({type(exc).__name__}: {exc})")
        if plan.steps is None:
            return Proposal(False, goal=plan.goal, note=f"no assist: {plan.why}")
        if np.linalg.norm(self.tcp()[0] - self._planned_at) > self.settings.reach_m:
            return Proposal(False, goal=plan.goal, note="no assist: the hand moved away while the twin planned")
        self._approach = Approach(plan.steps, last_tcp, last_grip, t, self.settings.speed_m_s, self.settings.turn_rad_s,
                                  self.tcp())
        return self._play(t)

    def _play(self, t: float) -> Proposal:
        approach = self._approach
        status = approach.update(t, self.tcp())
        if status == "":
            return Proposal(True, approach.target, approach.grip, self.goal, 1.0, 1.0, approach.label)
        self._approach = None
        if status == "done":
            note = "set down: handed back" if self.goal == TOWER else "lifted: handed back"
        else:
            note = status
        return Proposal(False, goal=self.goal, note=note)

    def close(self) -> None:
        self.stop("closed")
