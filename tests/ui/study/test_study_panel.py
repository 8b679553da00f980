"""The Study panel's controls log the right events in the journal: buttons, one-key shortcuts
(not while typing), reset, notes, undo, and a refused action becomes a status message."""

from __future__ import annotations

from PySide6.QtCore import Qt

from telesim_gui.core.study.session import Step
from telesim_gui.ui.study.event_keys import EVENT_KEYS

from .conftest import begin, logged

KEYS = {k.kind: getattr(Qt.Key, f"Key_{k.key}") for k in EVENT_KEYS}


def test_each_event_key_logs_its_event_and_the_buttons_say_their_key(qtbot, panel, mode):
    begin(mode)
    panel.start_button.click()
    assert mode.session.step == Step.RUNNING
    for kind, key in KEYS.items():
        qtbot.keyClick(panel, key)
        assert logged(mode)[-1] == (kind, "manual"), kind
    shown = {a.text() for a in panel.shortcut_actions()}
    assert {"Pick (P)", "Place (L)", "Drop (D)", "Collapse (X)", "Tower (T)", "Note… (N)", "Undo (Ctrl+Z)"} <= shown
    assert panel.reset_button.text() == "Reset cubes (R)"
    qtbot.waitUntil(lambda: panel.counters.cell("tower", "manual") == "1")
    assert panel.counters.cell("pick", "manual") == "1"
    assert "Logged tower" in panel.last_event.text()


def test_buttons_log_too_and_reset_logs_and_resets_the_twin(qtbot, panel, mode):
    begin(mode)
    panel.start()
    panel.event_actions["pick"].trigger()
    panel.reset_button.click()
    assert logged(mode)[-2:] == [("pick", "manual"), ("reset", "manual")]
    assert panel.resets == [True]
    panel.pause_button.click()
    assert mode.session.step == Step.PAUSED
    panel.start_button.click()  # reads Resume while paused
    assert mode.session.step == Step.RUNNING


def test_keys_do_nothing_while_typing_a_note_and_the_note_is_logged(qtbot, panel, mode):
    begin(mode)
    panel.start()
    qtbot.keyClick(panel, Qt.Key.Key_N)
    assert panel.note_edit.isVisible() and panel.note_edit.hasFocus()
    qtbot.keyClicks(panel.note_edit, "pdl tx")  # every letter is an event key
    qtbot.keyClick(panel.note_edit, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert [e for e, _ in logged(mode)] == ["phase_start"]
    qtbot.keyClicks(panel.note_edit, "participant sneezed")
    qtbot.keyClick(panel.note_edit, Qt.Key.Key_Return)
    note = mode.journal.events(mode.session.session_id)[-1]
    assert (note.event, note.note) == ("note", "participant sneezed")
    assert not panel.note_edit.isVisible()


def test_undo_takes_back_the_last_manual_event_only(qtbot, panel, mode):
    begin(mode)
    panel.start()
    qtbot.keyClick(panel, Qt.Key.Key_P)
    qtbot.keyClick(panel, Qt.Key.Key_L)
    qtbot.keyClick(panel, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert logged(mode) == [("phase_start", "manual"), ("pick", "manual")]
    undone = [e for e in mode.journal.events(mode.session.session_id, include_undone=True) if e.undone]
    assert [e.event for e in undone] == ["place"]  # kept in the journal, marked
    assert "Undone: place" in panel.last_event.text()
    qtbot.waitUntil(lambda: panel.counters.cell("place", "manual") == "0")
    panel.undo()
    panel.undo()  # nothing left: the phase_start is not the experimenter's to take back
    assert logged(mode) == [("phase_start", "manual")]
    assert panel.last_event.text() == "Nothing of yours to undo in this phase"


def test_refused_actions_become_status_messages(qtbot, panel, mode):
    qtbot.keyClick(panel, Qt.Key.Key_P)  # no session at all
    assert "No session" in panel.messages[-1]
    begin(mode)
    qtbot.keyClick(panel, Qt.Key.Key_P)  # a session, but no phase started
    assert "no phase is running" in panel.messages[-1]
    panel.pause()
    assert "cannot pause" in panel.messages[-1]
    assert logged(mode) == []
    assert not panel.pause_button.isEnabled() and panel.start_button.text() == "Start training"


def test_next_skips_the_ready_phase(qtbot, panel, mode):
    begin(mode)
    assert panel.next_button.text() == "Skip phase"
    panel.next_button.click()
    assert (mode.session.phase, mode.session.step) == ("task", Step.READY)
    qtbot.waitUntil(lambda: panel.start_button.text() == "Start task")
