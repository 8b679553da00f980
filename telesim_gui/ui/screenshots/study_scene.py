"""Study mode mid-phase: the built-in TELESIM protocol open in the Study dock, a participant's
task phase running with its countdown, the autopilot (the scripted operator) building the first
tower through the pipeline, and the picks and places counted by the experimenter and the twin.

The runner plays both people: the autopilot plays the participant, and the runner presses the
experimenter's key (P, L, …) each time the twin's detector logs an event, as an experimenter
watching the arm would — so the Experimenter and Twin columns both fill, as in a real session.
Participant number 2 takes the UR3 condition first (Latin square), the profile already open.
"""

from __future__ import annotations

from pathlib import Path

from telesim_gui.core.study.protocol_loader import DEFAULT_PROTOCOL
from telesim_gui.core.study.records import TASK_EVENTS, Participant
from telesim_gui.core.study.session import Step
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.screenshots.main_scene import keep_engaged, open_main_window, window_ready
from telesim_gui.ui.screenshots.scene_kit import (
    PANELS_POLL_S,
    SceneFailed,
    grab,
    let_run,
    wait_until,
)

PARTICIPANT = Participant("P02", 2, consent=True)
# Mid-phase: the first cube placed and the second one picked up (in the gripper, over the table).
WANTED = {"pick": 2, "place": 1}
TOWER_TIMEOUT_S = 300.0
RECORDING_REFUSED = "Recording not started"  # how the window says a recording was refused  # the autopilot runs in real time; a busy 2-core PC slows the pipeline


def start_task_phase(window: MainWindow) -> None:
    """The protocol opened as the experimenter would (the Study dock's Open), the participant
    begun, training skipped (the Next button), the task phase started."""
    link = window.study_link
    setup, panel = link.panel.setup, link.panel
    setup.protocol_box.setCurrentText(DEFAULT_PROTOCOL)
    if not setup.open_study():
        raise SceneFailed(f"the protocol '{DEFAULT_PROTOCOL}' cannot be opened: {setup.problems.text()}")
    link.mode.begin(PARTICIPANT)
    session = link.mode.session
    if session.condition is None or session.condition.robot != window.session.loaded.label:
        raise SceneFailed(f"participant {PARTICIPANT.number} does not start on the open profile")
    if session.phase != "task":
        panel.next()  # Skip phase: the training
    said: list[str] = []
    window.statusBar().messageChanged.connect(said.append)  # the recording's refusal is said there
    panel.start()
    if session.step != Step.RUNNING or session.phase != "task":
        raise SceneFailed(f"the task phase did not start (the session is {session.step}, {session.phase})")
    window.docks.docks["study"].raise_()
    recording_started(window, said)


def recording_started(window: MainWindow, said: list[str]) -> None:
    """The phase records (Record each phase is on by default): a picture saying so must not show
    a recording that failed to start. `said`: the status bar's messages since the phase started."""
    control = window.recordings.control

    def answered() -> bool:
        refused = [line for line in said if line.startswith(RECORDING_REFUSED)]
        if refused:
            raise SceneFailed(f"the phase's recording did not start: {refused[0].splitlines()[0]}")
        return bool(control.path) and not control.pending

    wait_until(answered, "the phase's recording started", timeout_s=60)


def autopilot_on(window: MainWindow) -> None:
    window.study_link.panel.autopilot_button.click()
    wait_until(lambda: "autopilot" in window.controller.source_name and window.engage_action.isChecked(),
               "the autopilot driving the twin, engaged", timeout_s=60)


def log_as_the_experimenter(window: MainWindow):
    """A check that does what the experimenter does meanwhile: presses the event's key for each
    event the twin logged since its last call, and engages again when a hold let the autopilot
    go (keep_engaged). True once the phase has got as far as WANTED."""
    panel = window.study_link.panel
    engaged = keep_engaged(window)

    def caught_up() -> bool:
        s = panel.session
        if s is None or s.step != Step.RUNNING:
            raise SceneFailed("the task phase stopped before the first tower was under way")
        engaged()
        twin, ours = s.counts("auto"), s.counts("manual")
        for kind in TASK_EVENTS:
            for _ in range(twin[kind] - ours[kind]):
                panel.event_actions[kind].trigger()
        return all(twin[kind] >= n for kind, n in WANTED.items())

    return caught_up


def shoot(out_dir: Path, size: tuple[int, int], work: Path, renderer: str = "auto") -> list[Path]:
    window = open_main_window(size, renderer)
    try:
        start_task_phase(window)
        autopilot_on(window)
        experimenter = log_as_the_experimenter(window)
        wait_until(experimenter, f"the twin detecting {WANTED}", timeout_s=TOWER_TIMEOUT_S)
        let_run(PANELS_POLL_S)
        # The picture is taken while the arm tracks (not in a hold the experimenter is about to
        # clear), its newest frame drawn.
        engaged, drawn = keep_engaged(window), window_ready(window)
        wait_until(lambda: experimenter() and engaged() and drawn(),
                   "the autopilot engaged and the twin drawn", timeout_s=TOWER_TIMEOUT_S)
        return [grab(window, out_dir / "study-mid-phase.png", size)]
    finally:
        window.close()
