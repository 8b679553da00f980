"""Study mode in the main window: the Study dock, its keys working from the twin view (and not
clashing with the window's own), R logging the reset it does, conditions opening their robot
and source, and the autopilot demo."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QKeySequence

from telesim_gui.ui.study.event_keys import STUDY_KEYS
from telesim_gui.ui.virtual_keys import MOVES
from tests.ui.windows import window_in_own_folders

from .conftest import activate, begin, logged, write_protocol


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    """One window for the module (each costs seconds to start and stop), in user folders of its
    own: it is made before the per-test ones exist."""
    with window_in_own_folders(tmp_path_factory) as (win, base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    """The shared window, active, with no session left over from the test before."""
    shared_window.study_link.mode.end()
    activate(qtbot, shared_window, owned=False)
    return shared_window


def test_study_keys_clash_with_no_window_key(window):
    study = set(STUDY_KEYS)
    ours = window.study_link.panel.shortcut_actions()
    assert {a.shortcut().toString() for a in ours} == study
    own = {s.toString() for a in window.actions() if a not in ours for s in a.shortcuts()}
    assert {"E", "C", "H", "R", "V", "Space", "Esc", "Ctrl+R", "Ctrl+L"} <= own
    assert not study & own
    assert not study & ({QKeySequence(int(k)).toString() for k in MOVES} | {"G"})  # the virtual controller's
    assert window.docks.docks["study"].widget().widget() is window.study_link.panel


def test_keys_from_the_twin_view_log_and_r_resets_and_logs(qtbot, window, tmp_path, ur3_copy):
    protocol = write_protocol(tmp_path / "pilot.yaml", training_s=0, conditions=[
        {"name": "A", "robot": "ur3_t42", "controller": "keyboard"}])
    window.study_link.mode.open(str(protocol), tmp_path / "study")
    begin(window.study_link.mode)
    window.study_link.panel.start()
    # The phase's recording is asked for without waiting; its answer is a status-bar line too.
    qtbot.waitUntil(lambda: window.recordings.control.by_study and not window.recordings.control.pending, timeout=10_000)
    window.twin_view.setFocus()
    for key in (Qt.Key.Key_P, Qt.Key.Key_L, Qt.Key.Key_X, Qt.Key.Key_R):
        qtbot.keyClick(window.twin_view, key)
    assert [e for e, _ in logged(window.study_link.mode)] == ["phase_start", "pick", "place", "collapse", "reset"]
    qtbot.waitUntil(lambda: window.statusBar().currentMessage() == "Cubes reset")  # the pipeline reset them
    window.docks.docks["study"].raise_()
    qtbot.keyClick(window.twin_view, Qt.Key.Key_N)  # a note: its line takes the keys
    qtbot.waitUntil(window.study_link.panel.note_edit.hasFocus)
    qtbot.keyClicks(window.study_link.panel.note_edit, "pldxt")  # typing is not logging
    qtbot.keyClick(window.study_link.panel.note_edit, Qt.Key.Key_Return)
    assert [(e.event, e.note) for e in window.study_link.mode.journal.events(window.study_link.mode.session.session_id)][-2:] == [
        ("reset", ""), ("note", "pldxt")]
    assert window.twin_view.hasFocus()  # back where the keys work


def test_a_condition_opens_its_robot_and_says_what_it_cannot_open(qtbot, window, tmp_path, ur3_copy):
    protocol = write_protocol(tmp_path / "pilot.yaml", conditions=[
        {"name": "A", "robot": str(ur3_copy), "controller": "Vive tracker", "source": "openvr"}])
    window.study_link.mode.open(str(protocol), tmp_path / "study")
    begin(window.study_link.mode)
    assert window.session.loaded.path == ur3_copy and window.session.loaded.origin == "file"
    shown = window.study_link.panel.condition_problems
    # The source is asked for without waiting; its refusal is shown when the pipeline answers.
    qtbot.waitUntil(lambda: shown.isVisible(), timeout=20_000)
    assert "Condition A: the source 'openvr' cannot be opened" in shown.text()
    assert "virtual" in window.controller.source_name.lower()
    # The demo: the autopilot drives, engaged; off gives the arm back to the virtual controller.
    window.study_link.panel.autopilot_button.click()
    qtbot.waitUntil(lambda: "autopilot" in window.controller.source_name and window.engage_action.isChecked(),
                    timeout=10_000)
    window.study_link.panel.autopilot_button.click()
    qtbot.waitUntil(lambda: "autopilot" not in window.controller.source_name
                    and not window.engage_action.isChecked(), timeout=10_000)
