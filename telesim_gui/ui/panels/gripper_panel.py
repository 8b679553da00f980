"""The gripper's live limits (force, command range, finger offsets) and what it reports now."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFormLayout, QGroupBox, QLabel, QWidget

from telesim_gui.core.config.gripper import Gripper
from telesim_gui.core.devices.gripper_output import GripperOutput
from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.core.teleop.status import GRIPPER, LimitsResult
from telesim_gui.ui.panels.bridge import GuiBridge
from telesim_gui.ui.panels.widgets import (
    NumberBox,
    refusal_label,
    show_value,
    stack_top_down,
    start_polling,
)

POLL_MS = 200  # 5 Hz: a finger closing takes ~0.5 s, so a few readings show it moving


def fingers(gripper: Gripper) -> list[str]:
    """The finger labels the profile's joints name, in order, each once ('' is no finger)."""
    return list(dict.fromkeys(j.finger for j in gripper.joints if j.finger))


class GripperPanel(QWidget):
    def __init__(self, limits: LimitsModel, gripper_output: GripperOutput, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("gripper-panel")
        self.limits = limits
        self.gripper_output = gripper_output
        self.rejection = refusal_label("gripper-rejection")
        stack_top_down(self, self._limits_group(), self._live_group(), self.rejection)
        GuiBridge(limits.changed, self._on_changed, self)
        GuiBridge(limits.rejected, self._on_rejected, self)
        self.refresh()
        self.timer = start_polling(self, POLL_MS, self.poll)

    def stop(self) -> None:
        """Stop polling (the docks call it before deleting the panel; the model may be gone)."""
        self.timer.stop()

    def _limits_group(self) -> QGroupBox:
        group = QGroupBox("Limits")
        self.form = QFormLayout(group)
        self.force_limit = NumberBox(lo=0.0, hi=100.0, decimals=1, step=1.0)
        self.force_limit.setObjectName("force-limit")
        self.force_limit.valueChanged.connect(self.limits.set_force_limit)
        self.form.addRow("Force limit (% of max)", self.force_limit)
        self.command_min = NumberBox(decimals=3, step=1.0)
        self.command_min.setObjectName("command-min")
        self.command_min.valueChanged.connect(lambda v: self._set_range(command_min=v))
        self.command_max = NumberBox(decimals=3, step=1.0)
        self.command_max.setObjectName("command-max")
        self.command_max.valueChanged.connect(lambda v: self._set_range(command_max=v))
        self.form.addRow("Open command", self.command_min)
        self.form.addRow("Closed command", self.command_max)
        self.offsets: dict[str, NumberBox] = {}
        for finger in fingers(self.limits.profile.gripper):
            box = NumberBox(decimals=3, step=1.0)
            box.setObjectName(f"offset-{finger}")
            box.valueChanged.connect(lambda v, finger=finger: self.limits.set_finger_offset(finger, v))
            self.offsets[finger] = box
            self.form.addRow(f"{finger.capitalize()} finger offset", box)
        return group

    def _live_group(self) -> QGroupBox:
        group = QGroupBox("Gripper now")
        form = QFormLayout(group)
        self.state = QLabel()
        self.state.setObjectName("gripper-state")
        self.position = QLabel()
        self.position.setObjectName("gripper-position")
        self.load = QLabel()
        self.load.setObjectName("gripper-load")
        for label in (self.state, self.position, self.load):
            label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        form.addRow("State", self.state)
        form.addRow("Position", self.position)
        form.addRow("Load", self.load)
        return group

    def _set_range(self, **end: float) -> None:
        g = self.limits.profile.gripper
        span = {"command_min": g.command_min, "command_max": g.command_max, **end}
        self.limits.set_gripper_range(span["command_min"], span["command_max"])

    def refresh(self) -> None:
        g = self.limits.profile.gripper
        show_value(self.force_limit, g.force_limit_pct)
        show_value(self.command_min, g.command_min)
        show_value(self.command_max, g.command_max)
        for box in (self.command_min, self.command_max, *self.offsets.values()):
            box.setSuffix(f" {g.command_unit}")
        for finger, box in self.offsets.items():
            show_value(box, g.offsets.get(finger, 0.0))

    def poll(self) -> None:
        status = self.gripper_output.status()
        unit = self.limits.profile.gripper.command_unit
        self.state.setText(status.state if not status.last_error else f"{status.state} — {status.last_error}")
        self.position.setText("—" if status.position is None else f"{status.position:.1f} {unit}")
        self.load.setText("—" if status.load_pct is None else f"{status.load_pct:.0f} %")

    def _on_changed(self, _profile) -> None:
        self.rejection.clear()
        self.refresh()

    def _on_rejected(self, refused: LimitsResult) -> None:
        # Safety edits are refused through the same model; show only what concerns this panel.
        if refused.part == GRIPPER:
            self.rejection.setText(f"Not applied — {refused.message}")
        self.refresh()
