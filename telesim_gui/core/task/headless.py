"""The autopilot's headless run: the pipeline, the task's physics and the detector in simulated
time, as fast as the machine goes (or capped at `speed` × real time).

One thread does everything in order each 2 ms cycle — sample, pipeline step, physics, detector —
so a run is deterministic and its speed is only the machine's: the same profile, length and
operator (with its seed) give the same commands and events, bit for bit
(tests/task/test_headless_determinism.py), which is what lets a population (population.py) run
its participants in other processes and a participant be run again from its seed.

How fast (issue 17): 4–5.7× real time on one core of the 2-core development machine (the
figures are in docs/command-line.md, autopilot, "How fast"; 2.1–2.5× before the work). It is
the live pipeline's own code at its own rates, so the speed came from that code's cost per
cycle, never from doing less: the 500 Hz loop works on Python floats where numpy's ~0.5 µs a
call on 6-vectors was most of the time; the link frames are worked out in floats from the URDF
(link_frames.py, PyBullet's own to 1e-15); and the collision check bounds its distances from
below in floats before it asks PyBullet (collision_culling.py), with the same verdicts — each
checked against what it replaced (tests/task/test_headless_fast_paths.py,
tests/twin/test_link_frames.py, tests/twin/test_collision_culling.py).

With `assistance` (not direct), an Assistant (core/task/assist/) stands between the operator's
samples and the pipeline as it does live, planning at once rather than on a thread (so the run
stays deterministic): every operator sample goes through it, its starts and ends are handed
over each sample (`on_assist`) and told to the autopilot, which holds the assist input by its
own rule (autopilot_assist.py).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.messages.command import JointCommand
from telesim_gui.core.messages.sample import PoseSample
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.motion.pipeline import MotionPipeline
from telesim_gui.core.rig.build import build_pipeline
from telesim_gui.core.rig.plan import RigPlan
from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.autopilot import Intent, TowerAutopilot
from telesim_gui.core.task.detector import TaskEvent
from telesim_gui.core.task.grasp_plan import GraspPlanner
from telesim_gui.core.task.operator_model import OperatorModel
from telesim_gui.core.task.task_twin import TaskTwin
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld

SAMPLE_HZ = 90.0  # the autopilot speaks as a VR tracker does
GEN0_THRESHOLD = 50_000  # allocations between collections of the youngest generation (gc: 700)


@dataclass
class AutopilotRun:
    simulated_s: float = 0.0
    wall_s: float = 0.0
    detected: list[TaskEvent] = field(default_factory=list)
    intended: list[Intent] = field(default_factory=list)
    towers: int = 0
    gave_up: int = 0
    holds: int = 0
    misses: list = field(default_factory=list)
    unplanned: int = 0
    assistance: str = "direct"
    assisted: int = 0  # grasps and places the twin finished for the operator (assisted_grasp)
    unassisted: int = 0  # ones it refused or left unfinished, which the operator then did
    assists: list = field(default_factory=list)  # the assistant's AssistEvents, in order

    @property
    def speedup(self) -> float:
        return self.simulated_s / self.wall_s if self.wall_s else float("nan")


def build_autopilot(loaded: LoadedProfile, task: TaskTwin, start_pose, reset: Callable[[], None],
                    arm_q: Callable) -> tuple[TowerAutopilot, TwinWorld]:
    """An autopilot planning on a twin world of its own (the pipeline's is reset every cycle)."""
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    collision = CollisionModel(world, kin, disabled=disabled_pairs(loaded.profile, loaded.path.parent))
    planner = GraspPlanner(kin, loaded.profile.model.base.xyz[:2], collision)
    pilot = TowerAutopilot(planner, loaded.profile.task, start_pose, task.cube_pose, reset, arm_q,
                           tower_height=lambda: len(task.detector.tower))
    return pilot, world


def run_headless(loaded: LoadedProfile, seconds: float, *, speed: float | None = None,
                 on_event: Callable[[TaskEvent], None] | None = None,
                 on_intent: Callable[[Intent], None] | None = None,
                 on_time: Callable[[float], None] | None = None,
                 should_stop: Callable[[], bool] = lambda: False,
                 on_step: Callable[[JointCommand, PoseSample | None, MotionPipeline, TaskTwin], None] | None = None,
                 operator: OperatorModel | None = None, assistance: Assistance | None = None,
                 on_assist: Callable | None = None, on_assist_state: Callable | None = None) -> AutopilotRun:
    """Run the autopilot for `seconds` of simulated time. `speed`: at most this × real time
    (None: as fast as possible). Events and intents are handed over as they happen; `on_time(t)`
    is told the simulated time every 10 ms (a study session's clock follows it); `on_step` sees
    every cycle once the task has followed its command (the recorder's tap). `operator`: a
    simulated person plays the scripted hand (operator_model.py; None: the ideal hand).
    `assistance`: the twin helps (None or direct: it does not); `on_assist(event)` is handed each
    AssistEvent as it comes. The same profile, seconds, operator (with its seed) and assistance
    give the same run, event for event. `on_assist_state(t, state)` sees the AssistState after each
    operator sample (the recorder's /assist/state)."""
    with ExitStack() as stack:
        pipeline = build_pipeline(loaded, RigPlan(source=None, output=None, gripper=None), stack)
        task = TaskTwin(loaded)
        stack.callback(task.close)
        pilot, world = build_autopilot(loaded, task, pipeline.kin.tcp_pose(pipeline.kin.home), task.reset_now,
                                       lambda: pipeline.q)
        stack.callback(world.close)
        if operator is not None:
            pilot.use_operator(operator)
        run = AutopilotRun()
        helper = _assistant(loaded, pipeline, task, pilot, assistance, run, on_assist, on_assist_state, stack)
        wall0 = time.perf_counter()
        try:
            with _collector_eased():
                _drive(run, pipeline, task, pilot, seconds, speed, on_event, on_intent, on_time, should_stop,
                       on_step, helper)
        finally:
            run.wall_s = time.perf_counter() - wall0
            run.towers, run.gave_up, run.holds = pilot.towers, pilot.gave_up, pipeline.counters.holds
            run.misses = list(pilot.misses)
            run.unplanned = pilot.unplanned
            run.assisted, run.unassisted = pilot.assisted, pilot.unassisted
    return run


@contextmanager
def _collector_eased():
    """The garbage collector out of the cycles' way while the run goes, as the live loop keeps it
    (runner.py): what exists now (twins, pipeline, autopilot) frozen, so a full collection does
    not walk it, and the youngest generation collected every GEN0_THRESHOLD allocations rather
    than 700 (each cycle allocates hundreds of small tuples, lists and arrays and frees them at
    once; its few cycles of references are still collected). Process-wide, and only the run's
    speed depends on it: 3-6 % of a 1-minute Baxter novice's CPU time (A/B, twice each)."""
    before = gc.get_threshold()
    gc.collect()
    gc.freeze()
    gc.set_threshold(GEN0_THRESHOLD, *before[1:])
    try:
        yield
    finally:
        gc.set_threshold(*before)
        gc.unfreeze()


def _assistant(loaded, pipeline, task, pilot, assistance, run, on_assist, on_state, stack) -> Callable | None:
    """`help(sample) -> sample` through the Assistant, which it closes at the end (it owns a twin
    world); None for direct control, where the operator's samples go straight to the pipeline."""
    if assistance is None or assistance.mode == "direct":
        return None
    from telesim_gui.core.task.assist.assisted_source import Assistant

    assistant = Assistant.for_pipeline(assistance, loaded, pipeline, task, threaded=False)
    stack.callback(assistant.close)
    run.assistance = assistance.mode
    pilot.use_assistance(assistance.mode, assistance.reach_m)

    def help_with(sample: PoseSample) -> PoseSample:
        emitted = assistant.process(sample)
        for event in assistant.take_events():
            run.assists.append(event)
            rebind = assistant.rebind
            pilot.assist_event(event.kind, event.note, rebind.position, rebind.orientation)
            if on_assist is not None:
                on_assist(event)
        if on_state is not None:
            on_state(sample.t, assistant.state)
        return emitted

    return help_with


def _drive(run: AutopilotRun, pipeline, task: TaskTwin, pilot: TowerAutopilot, seconds: float, speed,
           on_event, on_intent, on_time, should_stop, on_step, helper=None) -> None:
    """One thread, in order each cycle: sample (through the assistant, if any), pipeline step,
    physics, detector."""
    period = 1.0 / pipeline.settings.rate_hz
    every = max(int(round(pipeline.settings.rate_hz / SAMPLE_HZ)), 1)
    sample = None
    seen_intents, seen_events = 0, 0
    wall0 = time.perf_counter()
    t = 0.0
    for k in range(int(seconds * pipeline.settings.rate_hz)):
        t = k * period
        if on_time is not None and k % 5 == 0:
            on_time(t)
        if k % every == 0:
            state = pilot.update(t, task.tcp_pose(), bound=pipeline.clutch.engaged)
            sample = PoseSample(t=t, position=state.hand[0].copy(), orientation=state.hand[1].copy(),
                                grip=state.grip, engage=state.engage, frame="robot", received=t,
                                assist=state.assist)
            if helper is not None:
                sample = helper(sample)
        cmd = pipeline.step(sample, t)
        task.follow(cmd)
        if on_step is not None:
            on_step(cmd, sample, pipeline, task)
        seen_events = _hand_over(task, seen_events, run.detected, on_event)
        for intent in pilot.intents[seen_intents:]:
            run.intended.append(intent)
            if on_intent:
                on_intent(intent)
        seen_intents = len(pilot.intents)
        if speed and k % 50 == 0:
            ahead = t / speed - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(ahead)
        if k % 500 == 0 and should_stop():
            break
    run.simulated_s = t + period if seconds > 0 else 0.0


def _hand_over(task: TaskTwin, seen: int, into: list, on_event) -> int:
    count, events = task.events_since(seen)
    for event in events:
        into.append(event)
        if on_event:
            on_event(event)
    return count


def compare(run: AutopilotRun) -> list[str]:
    """Where the detected events differ from what the autopilot meant to do (empty: they agree).
    Compared in order by kind and cube, over pick, place and tower."""
    kinds = ("pick", "place", "tower")
    meant = [(i.kind, i.cube) for i in run.intended if i.kind in kinds]
    seen = [(e.kind, e.cube) for e in run.detected if e.kind in kinds]
    problems = []
    for n, (a, b) in enumerate(zip(meant, seen, strict=False)):
        if a != b:
            problems.append(f"event {n + 1}: the autopilot did {a[0]} {a[1]}".rstrip() + f", the twin saw {b[0]} {b[1]}".rstrip())
            break
    # At the end one action may be half-recorded: detected but not yet marked by the autopilot
    # (it marks a place after its pause), or marked but not yet judged (a cube still settling).
    if abs(len(seen) - len(meant)) > 1:
        problems.append(f"{len(meant)} scripted events, {len(seen)} detected")
    others = [e for e in run.detected if e.kind not in kinds]
    problems += [f"the twin saw a {e.kind} at {e.t:.1f} s{(' of ' + e.cube) if e.cube else ''}" for e in others]
    return problems


