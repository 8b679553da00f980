"""One output device (robot or gripper) as a row: its state, rate and last error, polled, and
Connect / Disconnect buttons calling the device's own connect() and close()."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtWidgets import QGridLayout, QLabel, QPushButton

from telesim_gui.ui.panels.status_text import describe_status


class DeviceRow:
    """Widgets placed in `grid` at `row`; `device()` is asked every time, because the window
    may swap the controller's output for a real driver."""

    def __init__(self, grid: QGridLayout, row: int, key: str, title: str, device: Callable[[], object],
                 on_problem: Callable[[str], None], may_connect: Callable[[], bool] = lambda: True):
        self.device = device
        self.may_connect = may_connect
        self._on_problem = on_problem
        self.title = title
        self.state = QLabel()
        self.state.setObjectName(f"{key}-state")
        self.state.setWordWrap(True)
        self.connect_button = QPushButton("Connect")
        self.connect_button.setObjectName(f"{key}-connect")
        self.connect_button.clicked.connect(self.connect)
        self.disconnect_button = QPushButton("Disconnect")
        self.disconnect_button.setObjectName(f"{key}-disconnect")
        self.disconnect_button.clicked.connect(self.disconnect)
        grid.addWidget(QLabel(title), row, 0)
        grid.addWidget(self.state, row, 1)
        grid.addWidget(self.connect_button, row, 2)
        grid.addWidget(self.disconnect_button, row, 3)

    def connect(self) -> None:
        device = self.device()
        if not self.may_connect():
            return
        try:
            device.connect()
        except Exception as exc:  # a driver's failure (serial port, network) is a message, not a crash
            self._on_problem(f"{self.title}: could not connect {device.name}: {exc}")
        self.poll()

    def disconnect(self) -> None:
        self.device().close()
        self.poll()

    def poll(self) -> None:
        device = self.device()
        status = device.status()
        self.state.setText(f"{device.name}: {describe_status(status)}")
        self.connect_button.setEnabled(self.may_connect() and status.state in ("disconnected", "error"))
        self.disconnect_button.setEnabled(status.state != "disconnected")
