"""Study mode wired into the main window: the Study dock, its keys, its status-bar lines, the
conditions opening their robot and source, and the autopilot demo.

The window keeps its own job (the twin, the pipeline, the E-stop); this is the one place that
knows both it and the study, so neither grows the other's concerns.
"""

from __future__ import annotations

from telesim_gui.ui.study.condition_setup import set_up_condition
from telesim_gui.ui.study.study_mode import StudyMode
from telesim_gui.ui.study.study_panel import StudyPanel


class WindowStudy:
    def __init__(self, window):
        """`window`: the MainWindow (its controller, open_profile, engage action, status bar)."""
        self.window = window
        self.mode = StudyMode(parent=window)
        self.panel = StudyPanel(self.mode, reset_twin=window._reset_twin_cubes, twin_detects=self.twin_detects)
        window.docks.add_study(self.panel)
        for action in self.panel.shortcut_actions():
            window.addAction(action)  # the keys also work with the Study dock floating
        self.panel.message.connect(self.say)
        self.panel.autopilot_toggled.connect(self.set_autopilot)
        self.mode.condition_due.connect(self.set_up_condition)

    def say(self, text: str, ms: int = 6000) -> None:
        self.window.statusBar().showMessage(text, ms)

    def twin_detects(self) -> bool:
        """The twin's detections count only while it mirrors the arm: a simulated robot output."""
        c = self.window.controller
        return c is not None and bool(c.robot_output.simulated)

    def set_up_condition(self, condition) -> None:
        problems = set_up_condition(self.window, condition)
        self.panel.show_condition_problems(problems)
        self.panel.refresh()  # the robot (and so the twin's column) may have changed
        if problems:
            self.say(problems[0], 10_000)

    def set_autopilot(self, on: bool) -> bool:
        """The demo: the scripted operator builds towers through the pipeline, engaged; off hands
        the arm back to the virtual controller, disengaged."""
        w = self.window
        if w.controller is None:
            self.panel.show_autopilot(False)
            return False
        try:
            w.controller.use_source("autopilot" if on else "virtual")
        except ValueError as exc:
            self.panel.show_autopilot(False)
            self.say(f"Autopilot unavailable: {exc}", 8000)
            return False
        w.engage_action.setChecked(on)
        w._engage_toggled(on)  # refuses (and says why) while the E-stop is latched
        return True
