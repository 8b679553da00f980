"""A phase of shared-autonomy.yaml sets its condition's assistance, pause keeps it, the phase's end
goes back to direct; the twin's help (the real in-process controller blending towards a cube the
virtual hand glides to) is logged as assist_start, source auto, and counted with no task event."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.study.records import Participant
from telesim_gui.core.teleop.commands import SetAssistance
from telesim_gui.testing.conformance.waiting import wait_until
from telesim_gui.ui.study.study_mode import StudyMode

WAIT_S = 30.0


def test_a_blend_phase_sets_its_mode_and_logs_the_twins_help(qtbot, controller, tmp_path):
    c = controller
    mode = StudyMode("shared-autonomy", tmp_path / "study")
    mode.open("shared-autonomy", tmp_path / "study")
    due: list[Assistance] = []
    mode.assistance_due.connect(due.append)
    try:
        session = mode.begin(Participant("P04", 4, consent=True))
        assert session.condition.name == "UR3 blend" and not mode.phase_assists
        session.start()
        qtbot.waitUntil(lambda: len(due) == 1, timeout=5000)
        assert due[0] == session.condition.assistance and (due[0].mode, due[0].max_blend) == ("blend", 0.6)
        assert mode.phase_assists
        assert c.post(SetAssistance(due[0])) == "assistance: blend"  # what the window does (ui/assist_view.py)
        c.set_engaged(True)
        assert wait_until(lambda: c.pipeline.clutch.engaged, WAIT_S)
        name, (cube, _q) = sorted(c.cube_poses().items())[0]
        start = c.task.tcp_pose()[0]
        logged = 0
        for point in np.linspace(start, np.add(cube, (0.0, 0.0, 0.06)), 60)[1:]:
            c.virtual.move_to(point)
            qtbot.wait(30)
            logged += mode.take_auto_events(c)
            if logged:
                break
        assert logged or wait_until(lambda: mode.take_auto_events(c), WAIT_S)
        marks = [(e.event, e.source, e.cube) for e in mode.journal.events(session.session_id)
                 if e.event.startswith("assist")]
        assert marks and marks[0] == ("assist_start", "auto", name.removeprefix("cube:")), marks
        assert all(n == 0 for n in session.counts("auto").values()) and session.towers("auto") == 0
        session.pause()
        qtbot.wait(200)
        assert len(due) == 1  # paused: the arm is held anyway, the mode stays the phase's
        session.resume()
        session.stop()
        qtbot.waitUntil(lambda: len(due) == 2, timeout=5000)
        assert due[1] == Assistance() and not mode.phase_assists
    finally:
        c.set_engaged(False)
        mode.shut_down()
