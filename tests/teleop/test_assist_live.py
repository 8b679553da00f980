"""The twin's help in the live session, through the real TeleopController (its 500 Hz loop, the
virtual controller at 90 Hz, the assistant planning on its own thread): SetAssistance wraps the
source; nothing starts without the assist key; held, the twin takes the approach and says so; a
disengage and the E-stop end it on the first sample after them; the hand-back does not move the
target more than one cycle can; the recording holds /assist/state; the mode changes only while
disengaged."""

from __future__ import annotations

import time

import numpy as np
import pytest

from telesim_gui.core.bench.audit import CommandAudit
from telesim_gui.core.recording.channels import ASSIST_STATE, COMMAND, TARGET
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.assist.assisted_source import AssistedSource
from telesim_gui.core.teleop import requests as rq
from telesim_gui.core.teleop.assist_link import ENGAGED
from telesim_gui.core.teleop.commands import SetAssistance
from telesim_gui.testing.conformance.waiting import wait_until
from tests.task.assist_rig import tcp_cap_m

WAIT_S = 30.0  # generous: a loaded 2-core machine is slow; nothing here is timed
CUBE = np.array([0.25, 0.30, -0.015])
GRASP = Assistance(mode="assisted_grasp")


class Events:
    """The controller's assist events as the window takes them, kept."""

    def __init__(self, controller):
        self.c, self.seen = controller, []

    def wait_for(self, kind: str, count: int = 1) -> bool:
        def arrived() -> bool:
            self.seen.extend(self.c.take_assist_events())
            return sum(e.kind == kind for e in self.seen) >= count
        return wait_until(arrived, WAIT_S)


def _engage(c) -> None:
    c.set_engaged(True)
    assert wait_until(lambda: c.pipeline.clutch.engaged, WAIT_S), c.pipeline.clutch.released_by


def _glide_above_cube(c) -> None:
    """To 7 cm above the cube, 5 mm at a time, as the arrow keys move the hand."""
    start = c.task.tcp_pose()[0]
    for point in np.linspace(start, CUBE + (0.0, 0.0, 0.07), 36)[1:]:
        c.virtual.move_to(point)
        assert wait_until(lambda p=point: np.linalg.norm(c.task.tcp_pose()[0] - p) < 0.01, WAIT_S)


def _press(c, events: Events, count: int) -> None:
    c.virtual.set_assist(True)
    assert events.wait_for("assist_start", count), (events.seen, c.assist_state)
    assert wait_until(lambda: c.assist_state.active and c.assist_state.phase not in ("", "planning"), WAIT_S)


def test_assisted_grasp_in_the_live_session(controller, tmp_path):
    c = controller
    c.task.place_cube("right", CUBE)
    path = tmp_path / "assist.mcap"
    c.start_recording(str(path))
    assert c.submit(rq.Post(SetAssistance(GRASP))).wait(WAIT_S) == "assistance: assisted_grasp"
    assert isinstance(c.runner.source, AssistedSource) and c.runner.source.inner is c.virtual
    assert c.assist_state.mode == "assisted_grasp" and not c.assist_state.active
    _engage(c)
    with pytest.raises(ValueError, match="only while the arm is disengaged"):
        c.post(SetAssistance(Assistance(mode="blend")))
    _glide_above_cube(c)
    events = Events(c)
    # In reach, engaged, but the key is not held: nothing starts.
    time.sleep(0.5)
    events.seen.extend(c.take_assist_events())
    assert not events.seen
    assert not c.assist_state.active

    # 1. A disengage ends it on the first sample after it: the very cycle the clutch lets go.
    _press(c, events, 1)
    c.set_engaged(False)
    assert events.wait_for("assist_end", 1)
    assert events.seen[-1].note in ("disengaged", "the engage gate is closed"), events.seen[-1]
    c.virtual.set_assist(False)

    # 2. The E-stop: the same, the window's trip read before the pipeline has acted on it.
    _engage(c)
    _press(c, events, 2)
    tripped_at = time.monotonic()
    c.trip_estop("test")
    assert events.wait_for("assist_end", 2)
    assert events.seen[-1].note == "E-stop", events.seen[-1]
    c.virtual.set_assist(False)
    time.sleep(0.1)
    reset_t = c.runner.now()  # the session's time: the E-stop held every command until here
    c.reset_estop().wait(WAIT_S)

    # 3. Held to the end: the twin takes the cube, lifts it and hands back.
    _engage(c)
    _press(c, events, 3)
    assert events.wait_for("assist_end", 3)
    assert events.seen[-1].note == "lifted: handed back", events.seen[-1]
    assert c.task.held == "right" and c.pipeline.clutch.engaged
    c.virtual.set_assist(False)
    time.sleep(0.1)
    c.set_engaged(False)
    summary = c.stop_recording()
    assert "0 dropped" in summary, summary
    _check_the_recording(path, c, tripped_at, reset_t)


def _check_the_recording(path, c, tripped_at: float, reset_t: float) -> None:
    records = list(Recording(path, {ASSIST_STATE, COMMAND, TARGET}))
    states = [r.value for r in records if r.topic == ASSIST_STATE]
    commands = {r.value.t: r.value for r in records if r.topic == COMMAND}
    assert states and all(s.mode == "assisted_grasp" for s in states[1:])
    # Every cycle of the assisted mode has its state (the first state may be direct's, before it).
    assisted = [s for s in states if s.mode == "assisted_grasp"]
    in_mode = [t for t in commands if t >= assisted[0].t]
    assert len(assisted) >= len(in_mode) - 2
    active = [s for s in states if s.active]
    assert active and {s.goal for s in active} == {"right"} and all(s.weight == 1.0 for s in active)
    phases = {s.phase for s in active}
    assert {"lining up", "descending", "closing", "lifting"} <= phases, phases
    ends = [k for k in range(1, len(states)) if states[k - 1].active and not states[k].active]
    assert len(ends) == 3
    # The disengage: the cycle that first commands nothing engaged is the cycle the state ends.
    first = ends[0]
    assert not commands[states[first].t].engaged and commands[states[first - 1].t].engaged
    # The E-stop: the first operator sample after the trip ends it, and nothing was engaged since.
    after_trip = next(s for s in states if s.received > tripped_at)
    assert not after_trip.active and after_trip.note == "E-stop"
    held = [cmd for t, cmd in commands.items() if states[ends[1]].t <= t < reset_t]
    assert held and all(not cmd.engaged and cmd.hold_reason == "E-stop" for cmd in held)
    # The hand-back: the target moves no more in that cycle, and the next ones, than a cycle can.
    hand_back = states[ends[2]].t
    # Each target beside the command of its cycle (both stamped with the cycle's time).
    by_time = {round(t, 6): cmd for t, cmd in commands.items()}
    targets = sorted((round(r.t, 6), r.value.position) for r in records if r.topic == TARGET)
    around = [(t, p) for t, p in targets if hand_back - 0.02 <= t <= hand_back + 0.05]
    assert len(around) > 5
    audit = CommandAudit(c.loaded, 500.0)
    try:
        for (t0, p0), (_t1, p1) in zip(around, around[1:], strict=False):
            step = float(np.linalg.norm(p1 - p0))
            assert step <= tcp_cap_m(audit, by_time[t0].q), f"{step * 1000:.2f} mm at t={t0:.3f}"
    finally:
        audit.close()


def test_direct_unwraps_and_a_new_source_keeps_the_mode(controller):
    c = controller
    c.post(SetAssistance(Assistance(mode="blend")))
    assert isinstance(c.runner.source, AssistedSource) and c.assist_state.mode == "blend"
    blend = c.assist.assistant
    c.use_source("script:figure8")
    assert wait_until(lambda: isinstance(c.runner.source, AssistedSource) and c.runner.source.inner is c.source
                      and c.source is not c.virtual, WAIT_S)
    assert c.assist.assistant is blend and c.assist_state.mode == "blend"
    c.use_source("virtual")
    assert wait_until(lambda: getattr(c.runner.source, "inner", None) is c.virtual, WAIT_S)
    assert c.post(SetAssistance(Assistance())) == "assistance: direct"
    assert c.runner.source is c.virtual and c.assist_state.mode == "direct" and c.assist.assistant is None
    assert c.post(SetAssistance(Assistance())) == "assistance: direct (unchanged)"


def test_a_mode_change_is_refused_while_engaged_and_bad_settings_are_words(controller):
    c = controller
    _engage(c)
    with pytest.raises(ValueError) as refused:
        c.post(SetAssistance(GRASP))
    assert str(refused.value) == ENGAGED
    assert c.runner.source is c.virtual and c.assist_state.mode == "direct"
    assert c.submit(rq.Post(SetAssistance("blend"))).error.startswith("SetAssistance takes the protocol's")
