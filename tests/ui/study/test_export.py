"""Export… writes events.csv, sessions.csv and questionnaire.csv with the headers of
docs/study-exports.md, for the whole study and for the session on screen."""

from __future__ import annotations

import csv

from PySide6.QtWidgets import QDialogButtonBox, QFileDialog

from telesim_gui.ui.study.setup_box import StudySetup
from telesim_gui.ui.study.study_mode import StudyMode

from .conftest import begin

EVENTS = "event_id,session_id,participant_id,condition,robot,controller,phase,event,t_s,wall_time,source,cube,tower_index,note,supersedes"
SESSIONS = ("session_id,participant_id,condition,robot,controller,phase,duration_s,picks,places,drops,collapses,"
            "towers,placing_rate,dropping_rate,collapse_rate,still_in_place_rate,tower_times_s,seq,"
            "assisted_s,assisted_share,assistance")
QUESTIONNAIRE = "participant_id,condition,item,value"


def rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def header(path):
    return path.read_text(encoding="utf-8").splitlines()[0]


def run_a_task(panel, mode, clock, number):
    session = begin(mode, number)
    session.skip()
    panel.start()
    for kind in ("pick", "place", "pick", "drop"):
        clock.advance(3)
        panel.log(kind)
    panel.undo()  # the drop is taken back: not exported
    clock.advance(200)
    panel.tick()
    panel.questionnaire_dialog.form.fields["seq"].buttons[6].click()
    panel.questionnaire_dialog.submit_button.click()
    return session


def test_export_writes_the_study_and_the_session(qtbot, panel, mode, clock, tmp_path):
    first = run_a_task(panel, mode, clock, 1)
    mode.end()
    second = run_a_task(panel, mode, clock, 2)
    out = tmp_path / "out"
    written = panel.setup.export(out)
    session_dir = out / "sessions" / second.session_id
    assert sorted(p.relative_to(out).as_posix() for p in written) == sorted(
        [f"{d}{name}" for d in ("", f"sessions/{second.session_id}/")
         for name in ("events.csv", "sessions.csv", "questionnaire.csv")])
    for folder in (out, session_dir):
        assert header(folder / "events.csv") == EVENTS
        assert header(folder / "sessions.csv") == SESSIONS
        assert header(folder / "questionnaire.csv") == QUESTIONNAIRE
    study_events = rows(out / "events.csv")
    assert {r["session_id"] for r in study_events} == {first.session_id, second.session_id}
    assert "drop" not in {r["event"] for r in study_events}
    session_events = rows(session_dir / "events.csv")
    assert {r["session_id"] for r in session_events} == {second.session_id}
    task = next(r for r in rows(session_dir / "sessions.csv") if r["phase"] == "task")
    assert (task["picks"], task["places"], task["drops"], task["placing_rate"], task["seq"]) == ("2", "1", "0", "0.5", "6")
    assert {(r["participant_id"], r["condition"], r["item"], r["value"]) for r in rows(session_dir / "questionnaire.csv")} \
        == {("P02", "B", "seq", "6")}
    assert f"Exported 6 files to {out}" == panel.messages[-1]


def test_the_export_button_asks_where_and_a_cancel_writes_nothing(qtbot, panel, mode, tmp_path, monkeypatch):
    begin(mode)
    answers = iter([str(tmp_path / "chosen"), ""])
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", lambda *a, **k: next(answers))
    panel.setup.export_button.click()
    assert header(tmp_path / "chosen" / "events.csv") == EVENTS
    before = len(panel.messages)
    panel.setup.export_button.click()  # cancelled
    assert len(panel.messages) == before


def _choose_enabled(folder: str) -> bool:
    """Whether Qt's own folder dialog, opened on `folder`, lets the experimenter press Choose."""
    dialog = QFileDialog(None, "Export the study to", folder)
    dialog.setFileMode(QFileDialog.FileMode.Directory)
    dialog.setOption(QFileDialog.Option.ShowDirsOnly)
    dialog.setOption(QFileDialog.Option.DontUseNativeDialog)
    dialog.show()
    try:
        return dialog.findChild(QDialogButtonBox).button(QDialogButtonBox.StandardButton.Open).isEnabled()
    finally:
        dialog.close()
        dialog.deleteLater()


def test_export_opens_on_the_default_folder_made_ready_so_choose_works(qtbot, panel, mode, monkeypatch):
    begin(mode)
    default = mode.folder / "exports"
    assert not default.exists()  # a new study: nothing exported yet
    asked = []

    def choose(_parent, _title, folder):
        asked.append(folder)
        return folder if _choose_enabled(folder) else ""  # what Choose would give, if it can be pressed

    monkeypatch.setattr(QFileDialog, "getExistingDirectory", choose)
    panel.setup.export_button.click()
    assert asked == [str(default)] and default.is_dir()
    assert header(default / "events.csv") == EVENTS
    assert panel.messages[-1] == f"Exported 6 files to {default}"


def test_the_study_folder_dialog_opens_where_choose_works(qtbot, protocol_file, tmp_path, monkeypatch):
    study = tmp_path / "new-study" / "pilot"  # not created: nothing is until a participant begins
    setup = StudySetup(StudyMode(str(protocol_file), study))
    qtbot.addWidget(setup)
    asked = []
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", lambda _p, _t, folder: asked.append(folder) or "")
    setup._browse()
    assert asked == [str(tmp_path)] and _choose_enabled(asked[0])
    assert not (tmp_path / "new-study").exists()
