"""What drives the arm and where its commands go: the pose source and the robot and gripper
outputs, each chosen from the drivers this installation has, with its live status.

The choices and their forms come from the driver registry (core/devices/registry.py): a driver
whose library is missing is listed, and says what to install. Whatever goes wrong while
connecting is one line in the panel; the virtual controller, which cannot fail, drives meanwhile,
and an output that cannot connect leaves the current one in place.

Connecting is a request the panel does not wait for (a device may take seconds to open, and the
window's E-stop must not wait behind it): the panel says "connecting…" and disables its buttons
until the pipeline answers. Connecting a new source while a device is live (a source other than
the virtual controller, a real robot output) asks first; going back to the virtual controller
never needs asking, since it stops the device from driving.
"""

from __future__ import annotations

from PySide6.QtWidgets import (
    QComboBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)
from shiboken6 import isValid

from telesim_gui.core.devices.registry import drivers
from telesim_gui.core.teleop.protocol import Teleop
from telesim_gui.core.teleop.requests import UseGripper, UseOutput, UseSource
from telesim_gui.ui.confirm import confirm_if_live
from telesim_gui.ui.panels.assist_box import AssistBox
from telesim_gui.ui.panels.device_row import DeviceRow
from telesim_gui.ui.panels.param_form import ParamForm
from telesim_gui.ui.panels.status_text import describe_status
from telesim_gui.ui.panels.widgets import (
    FittedStack,
    refusal_label,
    shrinkable,
    stack_top_down,
    start_polling,
)
from telesim_gui.ui.pipeline_calls import estop_latched, gone, submit

POLL_MS = 500  # 2 Hz: connection states change on human time scales
VIRTUAL, UDP, SCRIPT, AUTOPILOT = "virtual", "udp", "script", "autopilot"


class DriverChooser(QWidget):
    """A list of one kind's drivers and the chosen one's form."""

    def __init__(self, kind: str, prefix: str, parent: QWidget | None = None,
                 before: tuple = (), after: tuple = ()):
        super().__init__(parent)
        box = QVBoxLayout(self)
        box.setContentsMargins(0, 0, 0, 0)
        self.kind = QComboBox()
        self.kind.setObjectName(f"{prefix}-kind")
        self.pages = FittedStack()
        self.forms: dict[str, ParamForm] = {}
        for key, title, text in before:
            self._add_note(key, title, text)
        for entry in drivers(kind):
            form = ParamForm(entry, prefix)
            self.forms[entry.scheme] = form
            self.kind.addItem(entry.title + ("" if form.available else " (unavailable)"), entry.scheme)
            self.pages.addWidget(form)
        for key, title, text in after:
            self._add_note(key, title, text)
        self.kind.currentIndexChanged.connect(self.pages.setCurrentIndex)
        shrinkable(self.kind, 16)
        box.addWidget(self.kind)
        box.addWidget(self.pages)

    def _add_note(self, key: str, title: str, text: str) -> None:
        note = QLabel(text)
        note.setWordWrap(True)
        self.kind.addItem(title, key)
        self.pages.addWidget(note)

    def choose(self, key: str) -> None:
        self.kind.setCurrentIndex(self.kind.findData(key))

    @property
    def chosen(self) -> str:
        return self.kind.currentData()

    def spec(self) -> str:
        """The chosen driver's spec, or ValueError saying what to fix."""
        form = self.forms.get(self.chosen)
        return self.chosen if form is None else form.spec()


class ConnectionPanel(QWidget):
    def __init__(self, controller: Teleop, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("connection-panel")
        self.controller = controller
        self.waiting: set[str] = set()  # "source", "output", "gripper": a request not yet answered
        self.message = refusal_label("connection-message")
        self.assist_box = AssistBox(controller)  # how the twin helps (ui/panels/assist_box.py)
        # The help with the hand right under the hand's source: at the bottom, a 768-pixel
        # screen left it below the fold, and an experimenter looking for it had to scroll.
        stack_top_down(self, self._source_group(), self.assist_box, self._output_group(), self.message)
        self.timer = start_polling(self, POLL_MS, self.poll)

    def stop(self) -> None:
        """Stop polling (the docks call it before deleting the panel; the model may be gone)."""
        self.timer.stop()

    # --- building ----------------------------------------------------------------------------
    def _source_group(self) -> QGroupBox:
        group = QGroupBox("Pose source")
        box = QVBoxLayout(group)
        self.sources = DriverChooser(
            "source", "source",
            before=((VIRTUAL, "Virtual controller", "Keyboard and on-screen jog; always available."),),
            after=((AUTOPILOT, "Autopilot (scripted operator)",
                    "A stand-in operator that stacks the cubes through the pipeline; it drives once engaged."),))
        self.kind = self.sources.kind
        buttons = QHBoxLayout()
        self.connect_button = QPushButton("Connect")
        self.connect_button.setObjectName("source-connect")
        self.connect_button.clicked.connect(self.connect_source)
        self.disconnect_button = QPushButton("Disconnect")
        self.disconnect_button.setObjectName("source-disconnect")
        self.disconnect_button.clicked.connect(self.disconnect_source)
        buttons.addWidget(self.connect_button)
        buttons.addWidget(self.disconnect_button)
        buttons.addStretch(1)
        self.source_state = QLabel()
        self.source_state.setObjectName("source-state")
        self.source_state.setWordWrap(True)
        box.addWidget(self.sources)
        box.addLayout(buttons)
        box.addWidget(self.source_state)
        return group

    def _output_group(self) -> QGroupBox:
        group = QGroupBox("Outputs")
        box = QVBoxLayout(group)
        c = self.controller

        def may_connect() -> bool:
            # While the E-stop is latched, (re)connecting an output must not be a way around it.
            return not estop_latched(c) and not gone(c)

        self.outputs = DriverChooser("output", "output")
        self.grippers = DriverChooser("gripper", "gripper")
        self.use_output_button = QPushButton("Use this robot output")
        self.use_output_button.setObjectName("output-use")
        self.use_output_button.clicked.connect(lambda: self.use("output"))
        self.use_gripper_button = QPushButton("Use this gripper")
        self.use_gripper_button.setObjectName("gripper-use")
        self.use_gripper_button.clicked.connect(lambda: self.use("gripper"))
        for widget in (QLabel("Robot"), self.outputs, self.use_output_button,
                       QLabel("Gripper"), self.grippers, self.use_gripper_button):
            box.addWidget(widget)
        grid = QGridLayout()
        grid.setColumnStretch(1, 1)
        self.robot_row = DeviceRow(grid, 0, "robot", "Robot", lambda: c.robot_output, self.show_problem,
                                   may_connect, lambda: self.use("output", c.robot_spec))
        self.gripper_row = DeviceRow(grid, 1, "gripper", "Gripper", lambda: c.gripper_output,
                                     self.show_problem, may_connect, lambda: self.use("gripper", c.gripper_spec))
        box.addLayout(grid)
        return group

    def source_field(self, driver: str, name: str) -> QWidget:
        """The editor of one parameter of a pose source's form (`driver`: UDP, SCRIPT, …), as
        the experimenter fills it in (tests do the same)."""
        return self.sources.forms[driver].fields[name]

    # --- acting ------------------------------------------------------------------------------
    def connect_source(self) -> bool:
        """Ask the pipeline to drive from the chosen source (after a question while a device is
        live); False if what was typed is not a source. The answer is shown when it comes."""
        self.message.clear()
        try:
            spec = self.sources.spec()
        except ValueError as exc:  # what was typed is not a source: say what to fix
            self.show_problem(str(exc))
            return False
        confirm_if_live(self, self.controller, f"Drive from {spec} instead", lambda: self._use_source(spec))
        return True

    def _use_source(self, spec: str, problem: str = "{}. The virtual controller drives the arm meanwhile.") -> None:
        self._request("source", UseSource(spec), problem)

    def disconnect_source(self) -> None:
        self.message.clear()
        if not self.controller.source_is_virtual:
            self._use_source("virtual")  # the default, never off: there is always a source

    def use(self, kind: str, spec: str | None = None) -> bool:
        """Ask to send the arm's (kind "output") or the gripper's commands to the chosen driver;
        False if what was typed is not a driver's spec."""
        self.message.clear()
        chooser = self.outputs if kind == "output" else self.grippers
        try:
            spec = chooser.spec() if spec is None else spec
        except ValueError as exc:
            self.show_problem(str(exc))
            return False
        what = "robot output" if kind == "output" else "gripper"
        request = UseOutput(spec) if kind == "output" else UseGripper(spec)
        self._request(kind, request, "{}. The current " + what + " stays in use.")
        return True

    def _request(self, kind: str, request, problem: str) -> None:
        """Send `request`; "connecting…" until it is answered, then the problem, if any."""
        controller = self.controller
        self.waiting.add(kind)

        def answered(message: str | None) -> None:
            if not isValid(self):  # a profile switched meanwhile: this panel is gone
                return
            self.waiting.discard(kind)
            if message is not None:
                self.show_problem(problem.format(message.rstrip(".")))
            self.poll()

        self.poll()
        submit(controller, request, lambda _v: answered(None), answered)

    def connect_at_start(self, pending: dict[str, str]) -> None:
        """{"source"|"output"|"gripper": spec} from the command line, asked for at once (the
        pipeline takes requests once it runs); a failure is this panel's message (the window
        opens anyway, on the defaults). Outputs first: the source must not drive the twin
        only to be moved over to a robot a moment later."""
        for kind in ("output", "gripper"):
            if kind in pending:
                self.use(kind, pending[kind])
        if "source" in pending:
            self._use_source(pending["source"], f"--source {pending['source']}: {{}}")

    def show_problem(self, message: str) -> None:
        self.message.setText(message)

    # --- showing -----------------------------------------------------------------------------
    def poll(self) -> None:
        c = self.controller
        state = "connecting…" if "source" in self.waiting else describe_status(c.source_status())
        self.source_state.setText(f"{c.source_name}: {state}")
        if c.source_name.startswith("autopilot") and self.sources.chosen != AUTOPILOT:
            # Started elsewhere (the Study dock's demo): the box says what drives.
            self.sources.choose(AUTOPILOT)
        down = gone(c)
        self.connect_button.setEnabled("source" not in self.waiting and not down)
        self.disconnect_button.setEnabled(not c.source_is_virtual and "source" not in self.waiting and not down)
        # While the E-stop is latched, (re)connecting an output must not be a way around it.
        latched = estop_latched(c) or down
        self.use_output_button.setEnabled(not latched and "output" not in self.waiting)
        self.use_gripper_button.setEnabled(not latched and "gripper" not in self.waiting)
        self.use_output_button.setText("Connecting…" if "output" in self.waiting else "Use this robot output")
        self.use_gripper_button.setText("Connecting…" if "gripper" in self.waiting else "Use this gripper")
        self.robot_row.poll()
        self.gripper_row.poll()
        self.assist_box.poll()
