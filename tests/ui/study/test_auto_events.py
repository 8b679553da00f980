"""The twin's detections: logged with source auto while a phase runs on a simulated robot,
taken and dropped on every other poll (so none lands in a later phase), compared with the
experimenter's counts in the panel."""

from __future__ import annotations

from dataclasses import dataclass, field

from telesim_gui.core.task.detector import TaskEvent

from .conftest import begin, logged


@dataclass
class RobotOutput:
    simulated: bool = True


@dataclass
class DetectingTwin:
    """The two things study mode reads from a controller, with detections queued by the test."""

    robot_output: RobotOutput = field(default_factory=RobotOutput)
    pending: list[TaskEvent] = field(default_factory=list)

    def detect(self, *kinds: str) -> None:
        self.pending += [TaskEvent(kind, 0.0, cube="front") for kind in kinds]

    def take_task_events(self) -> list[TaskEvent]:
        taken, self.pending = self.pending, []
        return taken

    def take_assist_events(self) -> list:
        return []


def test_detections_are_logged_as_auto_only_while_a_phase_runs(mode):
    twin = DetectingTwin()
    twin.detect("pick")
    assert mode.take_auto_events(twin) == 0  # no session: taken and dropped
    assert twin.pending == []
    session = begin(mode)
    twin.detect("pick", "place")
    assert mode.take_auto_events(twin) == 0  # ready, not running
    session.start()
    twin.detect("pick", "place", "tower")
    assert mode.take_auto_events(twin) == 3
    events = mode.journal.events(session.session_id)
    assert [(e.event, e.source, e.cube) for e in events[1:]] == [
        ("pick", "auto", "front"), ("place", "auto", "front"), ("tower", "auto", "front")]
    assert session.counts("auto")["tower"] == 1 and session.counts("manual")["tower"] == 0
    session.pause()
    twin.detect("drop")
    assert mode.take_auto_events(twin) == 0  # paused: the participant rests
    session.resume()
    assert mode.take_auto_events(twin) == 0  # the paused-time drop did not wait for the resume
    assert [e for e, _ in logged(mode)].count("drop") == 0


def test_a_real_robot_leaves_the_log_to_the_experimenter(mode):
    twin = DetectingTwin(RobotOutput(simulated=False))
    begin(mode).start()
    twin.detect("pick")
    assert mode.take_auto_events(twin) == 0
    assert twin.pending == []


def test_the_panel_marks_where_experimenter_and_twin_disagree(qtbot, panel, mode):
    panel.twin_detects = lambda: True
    twin = DetectingTwin()
    begin(mode).start()
    panel.log("pick")
    panel.log("place")
    twin.detect("pick", "drop")
    mode.take_auto_events(twin)
    qtbot.waitUntil(lambda: panel.counters.cell("drop", "auto") == "1")
    assert panel.counters.cell("pick", "manual") == panel.counters.cell("pick", "auto") == "1"
    assert panel.counters.cell("reset", "auto") == "—"  # the twin never logs resets
    verdict = panel.counters.verdict.text()
    assert "place 1 / 0" in verdict and "drop 0 / 1" in verdict and "pick" not in verdict


def test_study_mode_reads_the_in_process_controller_as_the_window_does(mode, controller):
    """TeleopController has what take_auto_events reads (the window's TeleopClient too)."""
    begin(mode).start()
    assert mode.take_auto_events(controller) == 0  # nothing detected on a still table
    assert controller.take_task_events() == []
