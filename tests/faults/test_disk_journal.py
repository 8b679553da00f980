"""A study journal on a disk that fails — full, read-only, missing, removed mid-session — says
so in one line naming the folder and what to do, keeps every event committed before the fault,
and goes on once the disk is back. The faults are real filesystems (tests/study/disks.py)."""

from __future__ import annotations

import shutil
import sqlite3

import pytest

from telesim_gui.core.study import journal_faults as faults
from telesim_gui.core.study.journal import FILENAME, StudyDiskFault, StudyJournal
from telesim_gui.core.study.protocol import Condition, Protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import Step, StudySession
from tests.study.disks import fill, read_only_view, small_disk

PROTOCOL = Protocol(name="faults", order="fixed", training_s=0.0, task_s=600.0,
                    conditions=[Condition(name="A", robot="ur3_t42", controller="keyboard")])


def running_session(folder, now):
    journal = StudyJournal.open(folder)
    session = StudySession(journal, PROTOCOL, Participant("P01", 1, consent=True), clock=lambda: now[0])
    session.start()
    return journal, session


def log_until_full(session, now) -> list:
    logged = []
    with pytest.raises(StudyDiskFault) as caught:
        for i in range(10_000):
            now[0] = 1.0 + i
            logged.append(session.log("note", note="x" * 500))
    return logged, caught.value


def one_line(fault: StudyDiskFault, folder) -> str:
    text = str(fault)
    assert "\n" not in text and text.startswith(str(folder)), text
    assert "None" not in text and "OperationalError" not in text and "unable to open" not in text
    return text


def test_a_full_disk_mid_session_says_so_keeps_every_event_and_goes_on_once_there_is_room(tmp_path):
    now = [0.0]
    with small_disk(tmp_path / "disk") as disk:
        folder = disk / "study"
        journal, session = running_session(folder, now)
        logged, fault = log_until_full(session, now)
        assert fault.kind == faults.FULL and len(logged) >= 1
        assert "free some space" in one_line(fault, folder)
        assert f"kept in {folder / FILENAME}" in str(fault)
        ids = [e.event_id for e in logged]
        assert [e.event_id for e in session.phase_events] == ids  # the session shows what the journal holds
        # The phase's end is refused too, and the session stays as the journal has it.
        now[0] = 10_000.0
        with pytest.raises(StudyDiskFault):
            session.tick()
        assert session.step == Step.RUNNING and journal.running_phase(session.session_id) is not None
        # Room again (a filler file was what used it up in a lab; here the WAL did): it goes on.
        journal.close()
        journal = StudyJournal.open(folder)  # every committed event reads back after reopening
        assert [e.event_id for e in journal.events(session.session_id) if e.event == "note"] == ids
        journal.close()


def test_after_the_disk_frees_up_the_same_session_logs_and_ends_its_phase(tmp_path):
    now = [0.0]
    with small_disk(tmp_path / "disk", kib=600) as disk:
        journal, session = running_session(disk / "study", now)
        first = session.log("pick")
        filler = fill(disk)
        now[0] = 5.0
        with pytest.raises(StudyDiskFault) as caught:
            for _ in range(200):  # the WAL may still have room for a page or two
                session.log("place")
        assert caught.value.kind == faults.FULL
        kept = [e.event_id for e in journal.events(session.session_id)]
        assert first.event_id in kept
        filler.unlink()
        after = session.log("drop")
        assert journal.fault is None and after.event_id > max(kept)
        now[0] = 600.0
        session.tick()
        assert session.step == Step.QUESTIONNAIRE
        assert journal.events(session.session_id)[-1].event == "phase_end"
        journal.close()


def test_a_read_only_folder_refuses_a_new_journal_in_one_line(tmp_path):
    (tmp_path / "media").mkdir()
    with read_only_view(tmp_path / "media", tmp_path / "ro") as ro:
        with pytest.raises(StudyDiskFault) as caught:
            StudyJournal.open(ro / "study")
        assert caught.value.kind == faults.READ_ONLY
        assert "make it writable" in one_line(caught.value, ro / "study")


def make_study(folder, events: int = 3, close: bool = True):
    journal = StudyJournal.open(folder)
    journal.add_participant(Participant("P01", 1, consent=True))
    sid = journal.start_session("P01", "p", "{}", ["A"])
    for i in range(events):
        journal.log(session_id=sid, participant_id="P01", condition="A", robot="r", controller="k",
                    phase="task", event="pick", t_s=float(i))
    if close:
        journal.close()
    return journal


@pytest.mark.parametrize("left_wal", [False, True], ids=["closed cleanly", "with a WAL still pending"])
def test_a_study_on_read_only_media_opens_to_read_with_every_event(tmp_path, left_wal):
    media = tmp_path / "media"
    live = make_study(media / "study", events=4, close=not left_wal)
    if left_wal:  # the app stopped before folding its WAL in: a copy taken now is what a crash leaves
        shutil.copytree(media / "study", media / "crashed")
        live.close()
        shutil.rmtree(media / "study")
        (media / "crashed").rename(media / "study")
        assert (media / "study" / f"{FILENAME}-wal").stat().st_size > 0
    with read_only_view(media, tmp_path / "ro") as ro:
        with pytest.raises(StudyDiskFault) as caught:
            StudyJournal.open(ro / "study")  # to write: refused, saying so
        assert caught.value.kind == faults.READ_ONLY
        with StudyJournal.open_to_read(ro / "study") as journal:
            assert journal.read_only
            assert [e.event for e in journal.events()] == ["pick"] * 4
            with pytest.raises(StudyDiskFault) as refused:
                journal.add_participant(Participant("P02", 2, consent=True))
            assert refused.value.kind == faults.READ_ONLY


def test_a_study_folder_that_cannot_be_made_is_missing_in_one_line(tmp_path):
    (tmp_path / "a-file").write_text("not a folder")
    with pytest.raises(StudyDiskFault) as caught:
        StudyJournal.open(tmp_path / "a-file" / "study")
    assert caught.value.kind == faults.MISSING
    assert "check the path" in one_line(caught.value, tmp_path / "a-file" / "study")


def test_a_folder_removed_mid_session_is_written_back_with_every_event_and_the_session_goes_on(tmp_path):
    now = [0.0]
    folder = tmp_path / "study"
    journal, session = running_session(folder, now)
    before = [session.log(kind).event_id for kind in ("pick", "place", "tower")]
    shutil.rmtree(folder)  # SQLite would go on writing into the deleted file, losing all of it
    with pytest.raises(StudyDiskFault) as caught:
        session.log("pick")
    assert caught.value.kind == faults.REMOVED
    text = one_line(caught.value, folder)
    assert f"written back to {folder / FILENAME}" in text and "do it again" in text
    saved = sqlite3.connect(folder / FILENAME)
    assert [r[0] for r in saved.execute("SELECT event_id FROM events WHERE event IN ('pick','place','tower')")] == before
    saved.close()
    again = session.log("pick")  # into the journal written back
    journal.close()
    with StudyJournal.open(folder) as reopened:
        assert [e.event_id for e in reopened.events(session.session_id)][-4:] == [*before, again.event_id]


def test_a_removed_folder_with_another_journal_in_its_place_is_saved_to_the_data_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("TELESIM_DATA_DIR", str(tmp_path / "data"))
    now = [0.0]
    folder = tmp_path / "study"
    journal, session = running_session(folder, now)
    kept = session.log("pick").event_id
    shutil.rmtree(folder)
    make_study(folder, events=1)  # someone put an older copy back: it is not overwritten
    with pytest.raises(StudyDiskFault) as caught:
        session.log("pick")
    rescued = list((tmp_path / "data" / "rescued").glob(f"study-*/{FILENAME}"))
    assert len(rescued) == 1 and str(rescued[0]) in str(caught.value)
    with StudyJournal.open(rescued[0]) as saved:
        assert kept in [e.event_id for e in saved.events(session.session_id)]
    with StudyJournal.open(folder) as older:
        assert len(older.events()) == 1
    journal.close()
