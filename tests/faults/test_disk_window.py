"""In the window, a study folder whose disk fills up mid-session is a dialog naming the folder
and what was not logged; every event before it stays in the journal, the session stays where
the journal has it, and logging goes on once there is room. A folder removed mid-session is
written back with every event, and the dialog says where. The disk is a real, small tmpfs."""

from __future__ import annotations

import shutil

import pytest
from PySide6.QtWidgets import QMessageBox

from telesim_gui.core.study.journal import FILENAME, StudyJournal
from telesim_gui.core.study.session import Step
from tests.study.disks import fill, read_only_view, small_disk
from tests.ui.study.conftest import activate, begin, write_protocol
from tests.ui.windows import window_in_own_folders


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    """One window for the module (each costs seconds to start and stop), in user folders of its own."""
    with window_in_own_folders(tmp_path_factory) as (win, base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    activate(qtbot, shared_window, owned=False)
    yield shared_window
    link = shared_window.study_link
    link.mode.end()
    link.mode.close_journal()
    if link.panel.disk_fault_dialog is not None:
        link.panel.disk_fault_dialog.close()


def start_phase(window, protocol_dir, folder):
    protocol = write_protocol(protocol_dir / "pilot.yaml", training_s=0, conditions=[
        {"name": "A", "robot": "ur3_t42", "controller": "keyboard"}])
    link = window.study_link
    link.panel.record_phases_box.setChecked(False)  # the recording's own faults are tested with it
    link.mode.open(str(protocol), folder)
    begin(link.mode)
    link.panel.start()
    assert link.mode.session.step == Step.RUNNING
    return link.mode, link.panel


def press(panel, kind: str) -> None:
    panel.event_actions[kind].trigger()  # what the key does (P, L, …)


def journal_ids(folder) -> list[int]:
    with StudyJournal.open_to_read(folder) as journal:
        return [e.event_id for e in journal.events()]


def test_a_full_disk_mid_session_is_a_dialog_and_every_event_before_it_is_kept(qtbot, window, tmp_path):
    with small_disk(tmp_path / "disk", kib=1024) as disk:
        folder = disk / "study"
        mode, panel = start_phase(window, tmp_path, folder)
        for kind in ("pick", "place", "tower"):
            press(panel, kind)
        before = [e.event_id for e in mode.journal.events()]
        assert len(before) == 4  # phase_start and the three
        filler = fill(disk)
        for _ in range(100):  # the journal's WAL may still hold a page or two
            press(panel, "pick")
            if panel.disk_fault_dialog is not None:
                break
        dialog = panel.disk_fault_dialog
        qtbot.waitUntil(lambda: dialog.isVisible(), timeout=5000)
        assert dialog.objectName() == "disk-fault" and dialog.icon() == QMessageBox.Icon.Critical
        assert dialog.text().startswith(str(folder)) and "the disk is full" in dialog.text()
        assert "\n" not in dialog.text() and "OperationalError" not in dialog.text()
        assert dialog.informativeText().startswith("The pick was not logged.")
        assert "disk is full" in window.statusBar().currentMessage()
        assert mode.session.step == Step.RUNNING
        kept = journal_ids(folder)
        assert kept[:4] == before  # nothing logged before the fault is lost
        assert [e.event_id for e in mode.session.phase_events] == kept[1:]  # the dock shows what is kept
        # The disk goes on refusing: the same spell is not a second dialog, only a status line.
        press(panel, "drop")
        assert panel.disk_fault_dialog is dialog and "The drop was not logged" in window.statusBar().currentMessage()
        # Room again: logging goes on in the same session.
        filler.unlink()
        press(panel, "drop")
        assert [e.event for e in mode.journal.events()][-1] == "drop"
        assert mode.journal.fault is None
        mode.end()
        mode.close_journal()  # before the disk goes


def test_a_folder_removed_mid_session_is_written_back_and_the_dialog_says_where(qtbot, window, tmp_path):
    folder = tmp_path / "study"
    mode, panel = start_phase(window, tmp_path, folder)
    press(panel, "pick")
    before = [e.event_id for e in mode.journal.events()]
    shutil.rmtree(folder)
    press(panel, "place")
    dialog = panel.disk_fault_dialog
    assert dialog is not None
    qtbot.waitUntil(lambda: dialog.isVisible(), timeout=5000)
    assert dialog.text().startswith(str(folder)) and "removed" in dialog.text()
    assert f"written back to {folder / FILENAME}" in dialog.text()
    assert journal_ids(folder) == before
    press(panel, "place")  # done again, as the dialog says: into the journal written back
    assert [e.event for e in mode.journal.events()][-1] == "place"
    assert len(journal_ids(folder)) == len(before) + 1


def test_a_study_on_read_only_media_opens_to_export_and_refuses_new_sessions(qtbot, window, tmp_path):
    media = tmp_path / "media"
    protocol_dir = tmp_path / "protocols"
    protocol_dir.mkdir()
    mode, panel = start_phase(window, protocol_dir, media / "study")
    for kind in ("pick", "place"):
        press(panel, kind)
    mode.end()
    mode.close_journal()
    with read_only_view(media, tmp_path / "ro") as ro:
        setup = panel.setup
        setup.protocol_box.setCurrentText(str(protocol_dir / "pilot.yaml"))
        setup.folder_edit.setText(str(ro / "study"))
        assert setup.open_study()
        assert mode.read_only and "read-only" in setup.problems.text()
        written = setup.export(tmp_path / "out")
        assert tmp_path / "out" / "events.csv" in written
        exported = (tmp_path / "out" / "events.csv").read_text(encoding="utf-8")
        assert ",pick," in exported and ",place," in exported
        assert setup.new_participant() is None
        assert "read-only" in window.statusBar().currentMessage()
        mode.close_journal()
