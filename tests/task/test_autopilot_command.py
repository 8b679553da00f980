"""`telesim-gui autopilot`: a simulated session written as a study (journal, exports, truth)."""

from __future__ import annotations

import csv
import subprocess
import sys

from telesim_gui.cli import main
from telesim_gui.core.study.exports import SESSION_EXPORT_COLUMNS
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.records import EVENT_COLUMNS, QUESTIONNAIRE_COLUMNS


def _rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


def test_a_short_session_writes_the_study_files_and_matches_its_script(tmp_path, capsys):
    out = tmp_path / "study"
    code = main(["autopilot", "--robot", "ur3_t42", "--out", str(out), "--minutes", "0.5",
                 "--participant", "P-AUTO", "--condition", "UR3 demo"])
    printed = capsys.readouterr()
    assert code == 0, printed.err
    assert "detected events match the script" in printed.out
    events = _rows(out / "events.csv")
    assert tuple(events[0]) == EVENT_COLUMNS
    body = [dict(zip(EVENT_COLUMNS, r, strict=True)) for r in events[1:]]
    assert {r["participant_id"] for r in body} == {"P-AUTO"}
    assert {r["condition"] for r in body} == {"UR3 demo"}
    kinds = [r["event"] for r in body]
    assert kinds[0] == "phase_start" and kinds[-1] == "phase_end"
    assert kinds.count("pick") >= 2 and kinds.count("place") >= 1
    assert all(r["source"] == "auto" for r in body if r["event"] in ("pick", "place", "tower"))
    sessions = _rows(out / "sessions.csv")
    assert tuple(sessions[0]) == SESSION_EXPORT_COLUMNS
    row = dict(zip(SESSION_EXPORT_COLUMNS, sessions[1], strict=True))
    assert row["phase"] == "task" and float(row["duration_s"]) == 30.0
    assert int(row["picks"]) == kinds.count("pick")
    assert tuple(_rows(out / "questionnaire.csv")[0]) == QUESTIONNAIRE_COLUMNS
    # Per session too, with the autopilot's own record beside the detected events.
    with StudyJournal.open(out) as journal:
        (session,) = journal.sessions()
        assert session.state == "closed"
    truth = _rows(out / "sessions" / session.session_id / "ground_truth.csv")
    assert truth[0] == ["t_s", "event", "cube"]
    assert [r[1] for r in truth[1:]].count("pick") in (kinds.count("pick"), kinds.count("pick") + 1)


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n", encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "telesim_gui", "autopilot", "--robot", str(bad), "--out",
                          str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and str(bad.name) in run.stderr
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "journal.sqlite").write_bytes(b"this is not a database" * 100)
    run = subprocess.run([sys.executable, "-m", "telesim_gui", "autopilot", "--out", str(corrupt), "--minutes", "0.1"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and "journal.sqlite" in run.stderr
    assert (corrupt / "journal.sqlite").read_bytes() == b"this is not a database" * 100  # left untouched
    assert main(["autopilot", "--out", str(tmp_path / "x"), "--minutes", "-1"]) == 2


def test_export_command_writes_the_files_from_a_journal(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["autopilot", "--out", str(out), "--minutes", "0.2"]) in (0, 1)
    for name in ("events.csv", "sessions.csv"):
        (out / name).unlink()
    assert main(["export", str(out), "--out", str(tmp_path / "again")]) == 0
    assert tuple(_rows(tmp_path / "again" / "events.csv")[0]) == EVENT_COLUMNS
    assert main(["export", str(tmp_path / "nothing-here")]) == 2
    assert "no study journal" in capsys.readouterr().err
