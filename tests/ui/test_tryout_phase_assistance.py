"""Found trying the window (issue 19 wave, H7): during a phase of `shared-autonomy.yaml` the
Study dock named the condition, the robot and the controller, but not how the twin helps: only
the status bar's line did, and only once the mode was not direct. The dock's condition line now
says the condition's assistance wherever a protocol has any."""

from __future__ import annotations

from telesim_gui.core.paths import RESOURCES_DIR
from telesim_gui.core.study.journal import StudyJournal
from telesim_gui.core.study.protocol_loader import load_protocol
from telesim_gui.core.study.records import Participant
from telesim_gui.core.study.session import StudySession
from telesim_gui.ui.study.phase_view import PhaseView


def _session(tmp_path, protocol, number):
    journal = StudyJournal.open(tmp_path / f"study-{protocol.name}")
    return StudySession(journal, protocol, Participant(f"P0{number}", number, consent=True))


def test_the_condition_line_says_how_the_twin_helps(qtbot, tmp_path):
    view = PhaseView()
    qtbot.addWidget(view)
    protocol = load_protocol(RESOURCES_DIR / "protocols" / "shared-autonomy.yaml", check_robots=False)
    view.show_session(_session(tmp_path, protocol, 2))  # Williams' row 2 begins with Baxter blend
    assert "Baxter blend" in view.condition.text()
    assert "assistance: blend, up to 60% towards the predicted cube" in view.condition.text()
    view.show_session(_session(tmp_path, protocol, 1))  # row 1 with Baxter direct
    assert "Baxter direct" in view.condition.text()
    assert "assistance: none (direct control)" in view.condition.text()

def test_a_protocol_of_direct_control_only_has_no_word_on_assistance(qtbot, tmp_path):
    view = PhaseView()
    qtbot.addWidget(view)
    view.show_session(_session(tmp_path, load_protocol(check_robots=False), 1))  # telesim-paper
    assert "Condition 1/" in view.condition.text() and "assistance" not in view.condition.text()
