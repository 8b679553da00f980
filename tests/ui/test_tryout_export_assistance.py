"""Found trying the window (issue 19 wave, H7): Export… in the Study dock wrote sessions.csv with
an empty `assistance` column for a phase of `shared-autonomy.yaml`'s "Baxter blend" (the
command line's `telesim-gui export` wrote "blend"), so the window's files could not be
analysed by mode. Both the study's files and the session's now name each condition's mode."""

from __future__ import annotations

import csv
import itertools

from telesim_gui.core.paths import RESOURCES_DIR
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import StudySession
from telesim_gui.ui.study.study_export import export_all


def _rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_windows_export_names_each_conditions_assistance_mode(tmp_path):
    protocol = load_protocol(RESOURCES_DIR / "protocols" / "shared-autonomy.yaml", check_robots=False)
    journal = StudyJournal.open(tmp_path / "study")
    seconds = itertools.count(0.0, 0.5)  # the session's clock: half a second a reading
    session = StudySession(journal, protocol, Participant("P02", 2, consent=True), clock=lambda: next(seconds))
    blend, direct = session.conditions[0], session.conditions[1]
    assert (blend.assistance.mode, direct.assistance.mode) == ("blend", "direct")  # Williams' row 2
    session.start()
    session.log("assist_start", cube="right", source="auto")
    session.log("assist_end", cube="right", note="the blend towards right faded out", source="auto")
    session.stop()
    out = tmp_path / "exports"
    export_all(journal, out, session.session_id)
    for path in (out / "sessions.csv", out / "sessions" / session.session_id / "sessions.csv"):
        [row] = _rows(path)
        assert (row["condition"], row["assistance"]) == (blend.name, "blend"), path
        assert float(row["assisted_s"]) > 0 and row["picks"] == "0"  # the marks are no task events
