"""The window offers the default study's interrupted sessions once it is shown (a dialog that
does not block), and the offer is a method a test can call directly."""

from __future__ import annotations

from telesim_gui.core import paths
from telesim_gui.core.study.session import Step
from telesim_gui.testing.clock import FakeClock
from telesim_gui.ui.main_window import MainWindow

from .test_recovery import crashed_session


def test_an_interrupted_session_is_offered_once_the_window_shows(qtbot):
    # Participant 2 meets the UR3 first: resuming keeps the profile that is open.
    session_id = crashed_session(paths.user_studies_dir() / "telesim-paper", "telesim-paper", FakeClock(), number=2)
    win = MainWindow(robot="ur3_t42", remember=False, offer_recovery=True)
    qtbot.addWidget(win)
    assert win.study_link.panel.setup.recovery_dialog is None  # not while being built: after show
    win.show()
    qtbot.waitUntil(lambda: win.study_link.panel.setup.recovery_dialog is not None, timeout=5000)
    assert win.study_link.panel.setup.recovery_dialog.isVisible()
    win.study_link.panel.setup.recovery_dialog.reject()  # "Decide later": nothing changes
    dialog = win.offer_study_recovery()  # the same offer, called directly
    assert dialog.sessions.count() == 1
    dialog.resume_button.click()
    session = win.study_link.mode.session
    assert (session.session_id, session.step) == (session_id, Step.PAUSED)
    assert session.counts()["pick"] == 2 and session.counts()["place"] == 1
    assert win.session.loaded.label == "ur3_t42"
    assert win.offer_study_recovery() is None  # the resumed session is no longer "interrupted"
    win.close()
    assert win.study_link.mode.journal is None  # closed with the window; the session stays open for next time


def test_tests_and_screenshots_are_not_offered_anything(qtbot):
    crashed_session(paths.user_studies_dir() / "telesim-paper", "telesim-paper", FakeClock(), number=2)
    win = MainWindow(robot="ur3_t42", remember=False)  # offer_recovery follows `remember`
    qtbot.addWidget(win)
    win.show()
    qtbot.wait(200)
    assert win.study_link.panel.setup.recovery_dialog is None
    win.close()
