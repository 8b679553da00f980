"""Found trying the replay on a `shared-autonomy.yaml` phase (issue 19 wave, H7): the twin's
assist_start / assist_end ticks were drawn in the phase's grey and the legend called them
"phase"; and right-click → "Correct event…" on one opened the dialog with "It was: pick", so an
experimenter could turn the twin's log of its help into a task event. The marks now have their
own colour and legend entry, and neither the menu nor the dialog offers to correct them."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QPoint, Qt

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.recording.timeline import ReplayTimeline
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.records import Participant
from telesim_gui.ui.replay.markers import COLOURS, PHASE_COLOUR, colour_of, legend_html
from telesim_gui.ui.replay.window import ReplayWindow
from tests.support.replay_session import SessionSpec, write_session

WHEN = "2026-01-01T10:15:00+01:00"
CONTEXT = dict(participant_id="P01", condition="UR3 blend", robot="ur3_t42", controller="vive")
EVENTS = (("assist_start", 1.0, "right", "auto"), ("pick", 2.5, "right", "manual"),
          ("assist_end", 4.0, "right", "auto"))


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A blend phase's recording where a study phase's lives, its journal beside it."""
    folder = tmp_path_factory.mktemp("study") / "study"
    with StudyJournal.open(folder) as journal:
        journal.add_participant(Participant("P01", 1, consent=True), wall_time=WHEN)
        session = journal.start_session("P01", "pilot", "{}", ["UR3 blend"], wall_time=WHEN)
        run = journal.start_phase(session, 0, "UR3 blend", "ur3_t42", "vive", "task", wall_time=WHEN)
        logged = [(t, journal.log(session_id=session, phase="task", event=kind, t_s=t, wall_time=WHEN,
                                  cube=cube, source=source, **CONTEXT)) for kind, t, cube, source in EVENTS]
        journal.end_phase(run, 6.0, WHEN)
    path = folder / "sessions" / session / "UR3 blend-task-101500.mcap"
    path.parent.mkdir(parents=True, exist_ok=True)
    spec = SessionSpec(seconds=6.0, size=(160, 120), study_events=tuple(logged),
                       metadata=(("session", session), ("participant", "P01"), ("condition", "UR3 blend"),
                                 ("phase", "task")))
    return write_session(path, spec).path


@pytest.fixture
def window(recording, qapp):
    win = ReplayWindow(ReplayTimeline.load(recording), load_profile("ur3_t42", deep=False), renderer=None)
    win.resize(1000, 700)
    win.show()
    yield win
    win.close()


def _right_click(qtbot, markers, marker):
    qtbot.mouseClick(markers, Qt.MouseButton.RightButton, pos=QPoint(round(markers.x_of(marker.t)), 8))
    return markers.context_menu.actions()


def test_assist_marks_have_their_own_colour_and_legend_entry(window):
    kinds = {m.kind for m in window.bar.markers.markers}
    assert {"assist_start", "assist_end", "pick"} <= kinds
    for kind in ("assist_start", "assist_end"):
        assert colour_of(kind).name() != PHASE_COLOUR
    legend = legend_html(window.bar.markers.markers)
    assert "assist start" in legend and COLOURS["assist_start"] in legend and "assist end" in legend
    assert "phase" not in legend, "no phase boundary in this recording: nothing to call a phase"


def test_an_assist_mark_is_not_offered_for_correction_and_a_pick_still_is(window, qtbot):
    markers = window.bar.markers
    start = next(m for m in markers.markers if m.kind == "assist_start")
    offered, why = _right_click(qtbot, markers, start)
    assert not offered.isEnabled() and "the twin's assist_start" in why.text()
    assert not window.correct_event(start) and "the twin's assist_start" in window.statusBar().currentMessage()
    assert window.corrections.dialog is None
    pick = next(m for m in markers.markers if m.kind == "pick")
    [offered] = _right_click(qtbot, markers, pick)
    assert offered.isEnabled()
    offered.trigger()
    assert window.corrections.dialog.event == pick.event
    window.corrections.dialog.reject()
    qtbot.waitUntil(lambda: window.corrections.dialog is None, timeout=10_000)
