"""The live safety limits: planes, joint-limit margin, speed caps and the workspace box.

Every edit goes to LimitsModel, which validates it and hands it to the running pipeline; the
panel only shows what the model holds, so a refused edit snaps back to the value in force and
its reason appears at the bottom. A refused plane normal is the exception (plane_table.py): it
is built one component at a time, so it stays as typed, marked, with the normal still in force
said under the table.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QFormLayout,
    QGroupBox,
    QHeaderView,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.teleop.limits_model import LimitsModel
from telesim_gui.core.teleop.status import SAFETY, LimitsResult
from telesim_gui.ui.panels.bridge import GuiBridge
from telesim_gui.ui.panels.limits_groups import AXES, planes_group, workspace_group
from telesim_gui.ui.panels.plane_table import PlaneTable
from telesim_gui.ui.panels.widgets import NumberBox, refusal_label, show_value

CAP_ROWS_SHOWN = 4


class SafetyPanel(QWidget):
    def __init__(self, limits: LimitsModel, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("safety-panel")
        self.limits = limits
        layout = QVBoxLayout(self)
        layout.addWidget(self._plane_group(), 1)
        layout.addWidget(self._caps_group())
        layout.addWidget(self._workspace_group())
        self.rejection = refusal_label("safety-rejection")
        layout.addWidget(self.rejection)
        GuiBridge(limits.changed, self._on_changed, self)
        GuiBridge(limits.rejected, self._on_rejected, self)
        self.refresh()

    # --- building ----------------------------------------------------------------------------
    def _plane_group(self) -> QGroupBox:
        self.planes = PlaneTable(self.limits)
        group = planes_group(self.planes, self.add_plane)
        group.layout().insertWidget(1, self.planes.problem)  # under the table, above Add plane
        return group

    def _caps_group(self) -> QGroupBox:
        group = QGroupBox("Margin and speed caps")
        form = QFormLayout(group)
        self.joint_margin = NumberBox(lo=-1.0, hi=10.0)
        self.joint_margin.setObjectName("joint-margin")
        self.joint_margin.valueChanged.connect(self.limits.set_joint_margin)
        form.addRow("Joint-limit margin (rad)", self.joint_margin)
        # 0 stays reachable so the schema, not the box, says why a zero scale is refused.
        self.speed_scale = NumberBox(lo=0.0, hi=1.0, step=0.05)
        self.speed_scale.setObjectName("speed-scale")
        self.speed_scale.valueChanged.connect(self.limits.set_speed_scale)
        form.addRow("Speed scale (0–1], on every cap", self.speed_scale)
        joints = self.limits.profile.arm.joints
        self.caps = QTableWidget(len(joints), 2)
        self.caps.setObjectName("velocity-caps")
        self.caps.setHorizontalHeaderLabels(["Velocity cap /s", "In force (× scale)"])
        self.caps.setVerticalHeaderLabels([j.name for j in joints])
        self.caps.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.caps.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
        for row in range(len(joints)):
            box = NumberBox(step=0.05)
            box.setObjectName(f"velocity-cap-{row}")
            box.valueChanged.connect(lambda v, row=row: self.limits.set_joint_velocity_cap(row, v))
            self.caps.setCellWidget(row, 0, box)
            effective = QTableWidgetItem()
            effective.setFlags(Qt.ItemFlag.ItemIsEnabled)  # read-only: derived from the two above
            self.caps.setItem(row, 1, effective)
        self.caps.resizeRowsToContents()
        # Four joints at a glance (the rest a scroll away), not the two a short dock left.
        rows = min(len(joints), CAP_ROWS_SHOWN)
        self.caps.setMinimumHeight(self.caps.horizontalHeader().sizeHint().height() + 2 * self.caps.frameWidth()
                                   + sum(self.caps.rowHeight(r) for r in range(rows)))
        form.addRow(self.caps)
        return group

    def _workspace_group(self) -> QGroupBox:
        self.workspace: dict[tuple[str, int], NumberBox] = {}

        def corner(end: str, k: int) -> NumberBox:
            box = NumberBox()
            box.setObjectName(f"workspace-{end}-{AXES[k]}")
            box.valueChanged.connect(lambda v: self._set_workspace(end, k, v))
            self.workspace[(end, k)] = box
            return box

        return workspace_group(corner)

    # --- editing -----------------------------------------------------------------------------
    def add_plane(self) -> bool:
        """A new plane on the workspace floor, facing up: it forbids nothing the box does not
        already forbid, so adding it changes no motion until the experimenter moves it."""
        safety = self.limits.profile.safety
        taken = {p.name for p in safety.planes}
        name = next(f"plane {n}" for n in range(1, len(taken) + 2) if f"plane {n}" not in taken)
        lo = safety.workspace.min
        return self.limits.add_plane(name, (0.0, 0.0, lo[2]), (0.0, 0.0, 1.0), slow_band=0.0)

    def _set_workspace(self, end: str, k: int, value: float) -> None:
        box = self.limits.profile.safety.workspace
        corners = {"min": list(box.min), "max": list(box.max)}
        corners[end][k] = value
        self.limits.set_workspace(corners["min"], corners["max"])

    # --- showing -----------------------------------------------------------------------------
    def refresh(self) -> None:
        profile = self.limits.profile
        safety = profile.safety
        self.planes.refresh()
        show_value(self.joint_margin, safety.joint_margin)
        show_value(self.speed_scale, safety.speed_scale)
        for row, joint in enumerate(profile.arm.joints):
            show_value(self.caps.cellWidget(row, 0), joint.velocity)
            self.caps.item(row, 1).setText(f"{joint.velocity * safety.speed_scale:.3g}")
        for (end, k), box in self.workspace.items():
            show_value(box, getattr(safety.workspace, end)[k])

    def _on_changed(self, _profile) -> None:
        self.rejection.clear()  # the last edit went through: an older refusal no longer applies
        self.refresh()

    def _on_rejected(self, refused: LimitsResult) -> None:
        # The gripper panel shows the gripper's; the plane table says a normal's itself.
        if refused.part == SAFETY and not self.planes.took(refused):
            self.rejection.setText(f"Not applied — {refused.message}")
        self.refresh()  # the refused value snaps back to the one in force
