"""What drives the arm and where its commands go: the pose source (virtual controller, a UDP
tracker, a scripted hand) and the robot and gripper outputs, each with its live status.

Whatever goes wrong while connecting is shown as one line in the panel; the virtual controller,
which cannot fail, is what runs meanwhile.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import (
    QComboBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.devices.udp_source import DEFAULT_HOST, DEFAULT_PORT
from telesim_gui.core.motion.scripts import SCRIPTS
from telesim_gui.core.teleop.controller import TeleopController
from telesim_gui.ui.panels.device_row import DeviceRow
from telesim_gui.ui.panels.source_choice import AUTOPILOT, SCRIPT, UDP, VIRTUAL, chosen_source
from telesim_gui.ui.panels.status_text import describe_status

POLL_MS = 500  # 2 Hz: connection states change on human time scales
KINDS = ((VIRTUAL, "Virtual controller"), (UDP, "UDP tracker"), (SCRIPT, "Scripted hand"),
         (AUTOPILOT, "Autopilot (scripted operator)"))


class ConnectionPanel(QWidget):
    def __init__(self, controller: TeleopController, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("connection-panel")
        self.controller = controller
        layout = QVBoxLayout(self)
        layout.addWidget(self._source_group())
        layout.addWidget(self._output_group())
        self.message = QLabel()
        self.message.setObjectName("connection-message")
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #b00020;")
        self.message.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        layout.addWidget(self.message)
        layout.addStretch(1)
        self.timer = QTimer(self)
        self.timer.setInterval(POLL_MS)
        self.timer.timeout.connect(self.poll)
        self.timer.start()
        self.poll()

    def stop(self) -> None:
        """Stop polling (the docks call it before deleting the panel; the model may be gone)."""
        self.timer.stop()

    # --- building ----------------------------------------------------------------------------
    def _source_group(self) -> QGroupBox:
        group = QGroupBox("Pose source")
        box = QVBoxLayout(group)
        self.kind = QComboBox()
        self.kind.setObjectName("source-kind")
        for kind, title in KINDS:
            self.kind.addItem(title, kind)
        self.fields = QStackedWidget()
        self.fields.addWidget(QLabel("Keyboard and on-screen jog; always available."))
        udp = QWidget()
        form = QFormLayout(udp)
        form.setContentsMargins(0, 0, 0, 0)
        self.host = QLineEdit(DEFAULT_HOST)
        self.host.setObjectName("udp-host")
        self.port = QLineEdit(str(DEFAULT_PORT))
        self.port.setObjectName("udp-port")
        self.device_id = QLineEdit()
        self.device_id.setObjectName("udp-device-id")
        self.device_id.setPlaceholderText("any device")
        form.addRow("Host", self.host)
        form.addRow("Port", self.port)
        form.addRow("Device id", self.device_id)
        self.fields.addWidget(udp)
        self.script = QComboBox()
        self.script.setObjectName("script-name")
        self.script.addItems(list(SCRIPTS))
        self.fields.addWidget(self.script)
        autopilot = QLabel("A stand-in operator that stacks the cubes through the pipeline; "
                           "it drives once engaged.")
        autopilot.setWordWrap(True)
        self.fields.addWidget(autopilot)
        self.kind.currentIndexChanged.connect(self.fields.setCurrentIndex)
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
        for widget in (self.kind, self.fields):
            box.addWidget(widget)
        box.addLayout(buttons)
        box.addWidget(self.source_state)
        return group

    def _output_group(self) -> QGroupBox:
        group = QGroupBox("Outputs")
        grid = QGridLayout(group)
        grid.setColumnStretch(1, 1)
        c = self.controller

        def may_connect() -> bool:
            # While the E-stop is latched, (re)connecting an output must not be a way around it.
            return not c.estop.latched

        self.robot_row = DeviceRow(grid, 0, "robot", "Robot", lambda: c.robot_output, self.show_problem,
                                   may_connect)
        self.gripper_row = DeviceRow(grid, 1, "gripper", "Gripper", lambda: c.gripper_output,
                                     self.show_problem, may_connect)
        return group

    # --- acting ------------------------------------------------------------------------------
    def connect_source(self) -> bool:
        c = self.controller
        self.message.clear()
        try:
            spec = chosen_source(self.kind.currentData(), host=self.host.text(), port=self.port.text(),
                                 device_id=self.device_id.text(), script=self.script.currentText())
        except ValueError as exc:  # what was typed is not a source: say what to fix
            self.show_problem(str(exc))
            return False
        try:
            c.use_source(spec)
        except ValueError as exc:  # a device that cannot open (port in use, no such device)
            self.show_problem(f"{str(exc).rstrip('.')}. The virtual controller drives the arm meanwhile.")
            return False
        finally:
            self.poll()
        return True

    def disconnect_source(self) -> None:
        self.message.clear()
        if not self.controller.source_is_virtual:
            self.controller.use_source("virtual")  # the default, never off: there is always a source
        self.poll()

    def show_problem(self, message: str) -> None:
        self.message.setText(message)

    # --- showing -----------------------------------------------------------------------------
    def poll(self) -> None:
        c = self.controller
        self.source_state.setText(f"{c.source_name}: {describe_status(c.source_status())}")
        if c.source_name.startswith("autopilot") and self.kind.currentData() != AUTOPILOT:
            # Started elsewhere (the Study dock's demo): the box says what drives.
            self.kind.setCurrentIndex(self.kind.findData(AUTOPILOT))
        self.disconnect_button.setEnabled(not c.source_is_virtual)
        self.robot_row.poll()
        self.gripper_row.poll()
