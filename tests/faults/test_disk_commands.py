"""On the command line, a disk fault under a study is one line naming the folder and what to do,
and exit 2 — never "internal error", never "None:" — for `export` (into a full disk, from and to
read-only media, from a missing folder) and `autopilot --out` (read-only, full at the start and
full mid-run). A study on read-only media exports in full. The disks are real (tests/study/disks.py)."""

from __future__ import annotations

import contextlib
import csv
import shutil
import sqlite3
import threading
import time

import pytest

from telesim_gui.cli import main
from telesim_gui.core.study.journal import FILENAME, StudyJournal
from telesim_gui.core.study.records import Participant
from tests.study.disks import fill, read_only_view, small_disk

EXIT_BAD_INPUT = 2

def a_study(folder, events: int = 3, close: bool = True) -> StudyJournal:
    journal = StudyJournal.open(folder)
    journal.add_participant(Participant("P01", 1, consent=True))
    sid = journal.start_session("P01", "p", "{}", ["A"])
    for i in range(events):
        journal.log(session_id=sid, participant_id="P01", condition="A", robot="r", controller="k",
                    phase="task", event="pick", t_s=float(i))
    if close:
        journal.close()
    return journal


def said_once(capsys, folder, *words: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(str(folder)), err
    for bad in ("internal error", "None:", "Traceback", "OperationalError"):
        assert bad not in err, err
    for word in words:
        assert word in err, err
    return err


def picks_exported(out) -> int:
    with open(out / "events.csv", newline="", encoding="utf-8") as fh:
        return sum(1 for row in csv.DictReader(fh) if row["event"] == "pick")


def test_export_into_a_full_disk_is_one_line_and_exit_2(tmp_path, capsys):
    a_study(tmp_path / "study")
    with small_disk(tmp_path / "disk") as disk:
        fill(disk)
        assert main(["export", str(tmp_path / "study"), "--out", str(disk / "out")]) == EXIT_BAD_INPUT
        said_once(capsys, disk / "out", "disk is full", "export to another folder")


@pytest.mark.parametrize("left_wal", [False, True], ids=["closed cleanly", "with a WAL still pending"])
def test_a_study_on_read_only_media_exports_every_event(tmp_path, capsys, left_wal):
    media = tmp_path / "media"
    live = a_study(media / "study", events=5, close=not left_wal)
    if left_wal:  # what a crash leaves: commits still in journal.sqlite-wal
        shutil.copytree(media / "study", media / "crashed")
        live.close()
        shutil.rmtree(media / "study")
        (media / "crashed").rename(media / "study")
    with read_only_view(media, tmp_path / "ro") as ro:
        before = sorted(p.name for p in (ro / "study").iterdir())
        assert main(["export", str(ro / "study"), "--out", str(tmp_path / "out")]) == 0
        assert picks_exported(tmp_path / "out") == 5
        assert sorted(p.name for p in (ro / "study").iterdir()) == before
        # Into the read-only study folder itself (export's default): refused, saying what to do.
        assert main(["export", str(ro / "study")]) == EXIT_BAD_INPUT
        said_once(capsys, ro / "study", "read-only", "export to another folder")


def test_export_of_a_missing_study_folder_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["export", str(tmp_path / "not-there")]) == EXIT_BAD_INPUT
    said_once(capsys, tmp_path / "not-there", "no study journal")


def test_autopilot_into_a_full_disk_is_one_line_and_exit_2(tmp_path, capsys):
    with small_disk(tmp_path / "disk") as disk:
        fill(disk)
        assert main(["autopilot", "--out", str(disk / "study"), "--minutes", "0.1"]) == EXIT_BAD_INPUT
        said_once(capsys, disk / "study", "disk is full", "free some space")


def test_autopilot_into_a_read_only_folder_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "media").mkdir()
    with read_only_view(tmp_path / "media", tmp_path / "ro") as ro:
        assert main(["autopilot", "--out", str(ro / "study"), "--minutes", "0.1"]) == EXIT_BAD_INPUT
        said_once(capsys, ro / "study", "read-only", "make it writable")


def fill_once_a_phase_runs(disk, journal_file, done: threading.Event) -> None:
    """Watch the autopilot's journal (as a second reader) and fill its disk once the phase runs."""
    while not done.is_set():
        with contextlib.suppress(sqlite3.Error):
            conn = sqlite3.connect(f"file:{journal_file}?mode=ro", uri=True)
            try:
                if conn.execute("SELECT count(*) FROM events WHERE event = 'phase_start'").fetchone()[0]:
                    fill(disk)
                    return
            finally:
                conn.close()
        time.sleep(0.01)


def test_autopilot_whose_disk_fills_mid_run_is_one_line_exit_2_and_keeps_the_journal(tmp_path, capsys):
    with small_disk(tmp_path / "disk", kib=4096) as disk:
        done = threading.Event()
        filler = threading.Thread(target=fill_once_a_phase_runs, args=(disk, disk / "study" / FILENAME, done))
        filler.start()
        try:
            code = main(["autopilot", "--out", str(disk / "study"), "--minutes", "2"])
        finally:
            done.set()
            filler.join(timeout=60)
        err = capsys.readouterr().err
        assert code == EXIT_BAD_INPUT, err
        line = [x for x in err.splitlines() if not x.startswith("autopilot on ")]
        assert len(line) == 1 and line[0].startswith(str(disk / "study")) and "disk is full" in line[0], err
        assert "internal error" not in err
        (disk / "filler").unlink()
        with StudyJournal.open_to_read(disk / "study") as journal:
            assert [e.event for e in journal.events()][:1] == ["phase_start"]  # what came before is kept
