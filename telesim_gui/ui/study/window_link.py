"""Study mode wired into the main window: the Study dock, its keys, its status-bar lines, the
conditions opening their robot and source, and the autopilot demo.

The autopilot drives whatever is connected. On the twin that is a demo; on a real robot the
pipeline refuses it ("the autopilot would drive a real robot …") unless the request allows it,
which it does only after the experimenter has said Yes to a question naming the robot.

The window keeps its own job (the twin, the pipeline, the E-stop); this is the one place that
knows both it and the study, so neither grows the other's concerns.
"""

from __future__ import annotations

from telesim_gui.core.teleop.requests import UseSource
from telesim_gui.ui.confirm import confirm, confirm_if_live
from telesim_gui.ui.pipeline_calls import submit
from telesim_gui.ui.study.condition_setup import set_up_condition
from telesim_gui.ui.study.study_mode import StudyMode
from telesim_gui.ui.study.study_panel import StudyPanel

REAL_ROBOT_REFUSAL = "the autopilot would drive a real robot"  # how the pipeline's refusal starts


class WindowStudy:
    def __init__(self, window):
        """`window`: the MainWindow (its controller, open_profile, engage action, status bar)."""
        self.window = window
        self.mode = StudyMode(parent=window)
        self.panel = StudyPanel(self.mode, reset_twin=window.reset_twin_cubes, twin_detects=self.twin_detects)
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
        set_up_condition(self.window, condition, self._condition_problems)

    def _condition_problems(self, problems: list[str]) -> None:
        self.panel.show_condition_problems(problems)
        self.panel.refresh()  # the robot (and so the twin's column) may have changed
        if problems:
            self.say(problems[0], 10_000)

    def set_autopilot(self, on: bool) -> None:
        """The demo: the scripted operator builds towers through the pipeline, engaged; off hands
        the arm back to the virtual controller, disengaged. The answer comes later: the button
        shows the request until then, and goes back off if it is refused."""
        w = self.window
        if w.controller is None:
            self.panel.show_autopilot(False)
            return
        if not on:
            self._use("virtual", on=False)
            return
        if w.controller.source_is_virtual:
            # A real robot output is the pipeline's to refuse; its own question follows then.
            self._use("autopilot", on=True)
            return
        confirm_if_live(w, w.controller, "Let the autopilot drive instead", lambda: self._use("autopilot", on=True),
                        lambda: self.panel.show_autopilot(False))

    def _use(self, spec: str, on: bool, allow_real_robot: bool = False) -> None:
        w = self.window
        controller = w.controller

        def done(_value) -> None:
            if w.controller is controller:
                w.controls.engage_toggled(on)  # refuses (and says why) while the E-stop is latched

        def refused(message: str) -> None:
            if w.controller is not controller:
                return
            self.panel.show_autopilot(False)
            if on and message.startswith(REAL_ROBOT_REFUSAL):
                self._ask_real_robot(controller)
            else:
                self.say(f"Autopilot unavailable: {message}", 8000)

        submit(controller, UseSource(spec, allow_real_robot=allow_real_robot), done, refused)

    def _ask_real_robot(self, controller) -> None:
        name = controller.robot_output.name
        text = (f"The autopilot will move the real robot ({name}) by itself, building towers, once "
                "engaged.\n\nIs the workspace clear, and is someone at the robot's own stop button?")

        def yes() -> None:
            if self.window.controller is controller:
                self.panel.show_autopilot(True)
                self._use("autopilot", on=True, allow_real_robot=True)

        confirm(self.window, "The autopilot and a real robot", text, yes, name="confirm-autopilot")

