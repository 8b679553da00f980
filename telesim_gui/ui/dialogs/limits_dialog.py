"""The robot safety limits dialog: joint limits and caps, margins, workspace box and safety planes.

Every widget is bound to one field of a LimitsDraft and writes straight into it; the draft is the
only state. After each edit the draft goes through the same checks as `telesim-gui robot check`,
and each message is shown on the field it names and in the list at the bottom. Save runs the full
check (the twin's reach too), writes the YAML with a backup and hands the new profile to
`on_applied`; Cancel discards the draft and writes nothing.
"""

from __future__ import annotations

import html
import re
import sys
from collections.abc import Callable
from datetime import datetime
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QCheckBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QListWidget,
    QTableWidget,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.config.limits_draft import LimitsDraft, Loc, field_problems
from telesim_gui.core.config.limits_save import (
    BACKUP_STAMP,
    LimitsSaveError,
    SavedProfile,
    backup_name,
    is_builtin,
    save,
    save_target,
    validate,
)
from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path
from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.twin.profile_checks import deep_problems
from telesim_gui.ui.panels.limits_groups import (
    PLANE_COLUMNS,
    planes_group,
    set_up_plane_table,
    workspace_group,
)
from telesim_gui.ui.panels.widgets import MARKED_STYLE, mark_problem

# Wide on purpose: a value out of range must reach the schema and get its message, not be clamped.
NUMBER_RANGE = 1e4
DECIMALS = 6
JOINT_COLUMNS = (("lower", "Lower"), ("upper", "Upper"), ("velocity", "Velocity cap /s"),
                 ("acceleration", "Acceleration cap /s²"))


def object_name(loc: Loc) -> str:
    """A field's widget name: ('safety', 'planes', 0, 'normal', 2) → 'safety.planes.0.normal.2'."""
    return ".".join(str(k) for k in loc)


def _short(path: Path) -> str:
    """A path as the experimenter knows it: relative to the working folder, or with ~ for home."""
    shown = display_path(path)
    home = str(Path.home())
    return "~" + shown[len(home):] if shown.startswith(home + "/") else shown


def latest_backup(target: Path) -> tuple[Path, datetime] | None:
    """The newest backup beside `target` and the time of the save that made it (from its name:
    the copy keeps the old file's own mtime), or None when there is none."""
    pattern = re.compile(re.escape(target.name) + r"\.(\d{8}-\d{6})(?:-(\d+))?\.bak")
    found = []
    for path in target.parent.glob(f"{target.name}.*.bak"):
        match = pattern.fullmatch(path.name)
        if match:
            found.append((match.group(1), int(match.group(2) or 1), path))
    if not found:
        return None
    stamp, _, path = max(found)
    return path, datetime.strptime(stamp, BACKUP_STAMP)


def backup_note(target: Path, now: datetime | None = None) -> str:
    """What Save does to the file it replaces, with the backup's real name (plain text)."""
    note = (f"Save writes {_short(target)} and keeps the previous file beside it as "
            f"{backup_name(target, now or datetime.now())} (named for the date and time of the save).")
    latest = latest_backup(target)
    if latest is not None:
        note += f" Latest backup: {latest[0].name}, saved {latest[1]:%d %b %Y at %H:%M:%S}."
    return note


def _fit_rows(table: QTableWidget) -> None:
    """Tall enough for every row: a joint hidden behind a scroll bar is a limit nobody checks."""
    rows = sum(table.rowHeight(r) for r in range(table.rowCount()))
    table.setMinimumHeight(rows + table.horizontalHeader().sizeHint().height() + 2 * table.frameWidth() + 2)


class _Number(QDoubleSpinBox):
    """A spin box that shows 2.15 as '2.15', not '2.150000'."""

    def textFromValue(self, value: float) -> str:
        text = f"{value:.{self.decimals()}f}".rstrip("0")
        return text + "0" if text.endswith(".") else text


class LimitsDialog(QDialog):
    def __init__(self, loaded: LoadedProfile, on_applied: Callable[[LoadedProfile], None] | None = None,
                 parent: QWidget | None = None, *, deep_check: bool = True):
        super().__init__(parent)
        self.setObjectName("limits-dialog")
        self.setWindowTitle(f"Safety limits — {loaded.label}")
        self.setStyleSheet(MARKED_STYLE)
        self.loaded = loaded
        self.draft = LimitsDraft.from_profile(loaded.profile)
        self.problems: list[Problem] = []
        self.saved: SavedProfile | None = None
        self._on_applied = on_applied
        self._deep_check = deep_check
        self._editors: dict[Loc, QWidget] = {}

        layout = QVBoxLayout(self)
        layout.addWidget(self._source_label())
        layout.addWidget(self._joint_group())
        row = QHBoxLayout()
        row.addWidget(self._caps_group())
        row.addWidget(self._workspace_group(), 1)
        layout.addLayout(row)
        layout.addWidget(self._plane_group(), 1)
        layout.addWidget(self._problem_group())
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel)
        self.save_button = self.buttons.button(QDialogButtonBox.StandardButton.Save)
        self.save_button.setObjectName("save-limits")
        self.buttons.button(QDialogButtonBox.StandardButton.Cancel).setObjectName("cancel-limits")
        self.buttons.accepted.connect(self.save_limits)
        self.buttons.rejected.connect(self.reject)
        layout.addWidget(self.buttons)
        self.resize(1000, 760)
        self.revalidate()

    def editor(self, loc: Loc) -> QWidget:
        """The editor of one field; KeyError when the draft has no such field (a removed plane's)."""
        return self._editors[loc]

    def marked(self) -> dict[Loc, str]:
        """The fields marked as having a problem, each with its tooltip (the problem, in words)."""
        return {loc: w.toolTip() for loc, w in self._editors.items() if w.property("problem")}

    # --- building ----------------------------------------------------------------------------
    def _source_label(self) -> QLabel:
        target = save_target(self.loaded)
        where = f"{self.loaded.label} — {_short(self.loaded.path)}"
        if is_builtin(self.loaded.path):
            note = (f"A built-in profile, never changed: Save writes your copy to {_short(target)}, "
                    "which is used from then on.")
        else:
            note = backup_note(target)
        # Rich text for the bold line: everything in it escaped, or a name's <…> would vanish as a tag.
        label = QLabel(f"<b>{html.escape(where)}</b><br>{html.escape(note)}")
        label.setObjectName("limits-source")
        label.setWordWrap(True)
        label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        return label

    def _number(self, loc: Loc, step: float = 0.01) -> _Number:
        box = _Number()
        box.setObjectName(object_name(loc))
        box.setRange(-NUMBER_RANGE, NUMBER_RANGE)
        box.setDecimals(DECIMALS)
        box.setSingleStep(step)
        box.setValue(self.draft.get(loc))
        box.setMinimumWidth(90)
        box.valueChanged.connect(lambda value, loc=loc: self._edit(loc, value))
        self._editors[loc] = box
        return box

    def _joint_group(self) -> QGroupBox:
        group = QGroupBox("Joint limits and caps (rad, rad/s, rad/s²; m for prismatic joints)")
        table = QTableWidget(len(self.draft.joints), len(JOINT_COLUMNS))
        table.setObjectName("joint-table")
        table.setHorizontalHeaderLabels([title for _, title in JOINT_COLUMNS])
        table.setVerticalHeaderLabels([j.name for j in self.draft.joints])
        table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        table.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
        for row in range(len(self.draft.joints)):
            for col, (key, _) in enumerate(JOINT_COLUMNS):
                table.setCellWidget(row, col, self._number(("arm", "joints", row, key)))
        table.resizeRowsToContents()
        _fit_rows(table)
        self.joint_table = table
        QVBoxLayout(group).addWidget(table)
        return group

    def _caps_group(self) -> QGroupBox:
        group = QGroupBox("Margins and caps")
        form = QFormLayout(group)
        form.addRow("Joint-limit margin (rad)", self._number(("safety", "joint_margin")))
        form.addRow("Speed scale (0–1]", self._number(("safety", "speed_scale")))
        form.addRow("Gripper force limit (%)", self._number(("gripper", "force_limit_pct"), step=1.0))
        return group

    def _workspace_group(self) -> QGroupBox:
        return workspace_group(lambda end, k: self._number(("safety", "workspace", end, k)))

    def _plane_group(self) -> QGroupBox:
        self.plane_table = QTableWidget(0, len(PLANE_COLUMNS))
        set_up_plane_table(self.plane_table)
        group = planes_group(self.plane_table, self.add_plane)
        self._fill_planes()
        return group

    def _fill_planes(self) -> None:
        """Rebuild the plane rows from the draft (after adding or removing one, rows shift)."""
        for loc in [loc for loc in self._editors if loc[:2] == ("safety", "planes")]:
            del self._editors[loc]
        table = self.plane_table
        old = [table.cellWidget(r, c) for r in range(table.rowCount()) for c in range(table.columnCount())]
        table.setRowCount(0)
        for widget in filter(None, old):
            # Out of the tree now, not at the next event loop pass: a stale row must not be found by name.
            widget.setParent(None)
            widget.deleteLater()
        table.setRowCount(len(self.draft.planes))
        for i in range(len(self.draft.planes)):
            base = ("safety", "planes", i)
            enabled = QCheckBox()
            enabled.setObjectName(object_name((*base, "enabled")))
            enabled.setChecked(self.draft.get((*base, "enabled")))
            enabled.toggled.connect(lambda on, loc=(*base, "enabled"): self._edit(loc, on))
            name = QLineEdit(self.draft.get((*base, "name")))
            name.setObjectName(object_name((*base, "name")))
            name.textEdited.connect(lambda text, loc=(*base, "name"): self._edit(loc, text))
            self._editors[(*base, "enabled")] = enabled
            self._editors[(*base, "name")] = name
            widgets: list[QWidget] = [enabled, name]
            widgets += [self._number((*base, key, k)) for key in ("point", "normal") for k in range(3)]
            widgets.append(self._number((*base, "slow_band")))
            remove = QToolButton()
            remove.setText("Remove")
            remove.setObjectName(f"remove-plane-{i}")
            remove.clicked.connect(lambda _=False, i=i: self.remove_plane(i))
            widgets.append(remove)
            for col, widget in enumerate(widgets):
                table.setCellWidget(i, col, widget)
        table.resizeRowsToContents()

    def _problem_group(self) -> QGroupBox:
        group = QGroupBox("Check (the same lines as `telesim-gui robot check`)")
        self.status = QLabel()
        self.status.setObjectName("limits-status")
        self.status.setWordWrap(True)
        self.problem_list = QListWidget()
        self.problem_list.setObjectName("limits-problems")
        self.problem_list.setMaximumHeight(120)
        box = QVBoxLayout(group)
        box.addWidget(self.status)
        box.addWidget(self.problem_list)
        return group

    # --- editing -----------------------------------------------------------------------------
    def _edit(self, loc: Loc, value) -> None:
        self.draft.set(loc, value)
        self.revalidate()

    def add_plane(self) -> None:
        self.draft.add_plane()
        self._fill_planes()
        self.revalidate()

    def remove_plane(self, index: int) -> None:
        self.draft.remove_plane(index)
        self._fill_planes()
        self.revalidate()

    def revalidate(self) -> None:
        """The fast checks on every edit; Save adds the twin's reach checks, which take seconds."""
        self._show(validate(self.draft, self.loaded))

    def _show(self, problems: list[Problem], error: str = "") -> None:
        self.problems = problems
        marks = field_problems(problems, self.draft)
        for loc, widget in self._editors.items():
            mark_problem(widget, "\n".join(marks.get(loc, [])))
        self.problem_list.clear()
        self.problem_list.addItems([str(p) for p in problems] + ([error] if error else []))
        count = len(problems)
        if error:
            self.status.setText("Not saved.")
        elif count:
            self.status.setText(f"{count} problem{'s' if count != 1 else ''}: fix the marked fields to save.")
        else:
            self.status.setText("Valid. Save checks the task's reach in the twin, then writes the file.")
        self.save_button.setEnabled(not problems and not error)

    # --- saving ------------------------------------------------------------------------------
    def save_limits(self) -> None:
        if self.problems:  # the button is disabled then; this also covers Enter pressed in a field
            return
        self.status.setText("Checking the edited profile in the twin…")
        QApplication.setOverrideCursor(Qt.CursorShape.WaitCursor)
        QApplication.processEvents()
        try:
            saved = save(self.draft, self.loaded, deep=deep_problems if self._deep_check else False)
        except ProfileInvalid as exc:
            self._show(exc.problems)
            self.save_button.setEnabled(False)  # until the next edit: the same draft would fail again
            return
        except LimitsSaveError as exc:
            self._show([], error=str(exc))
            return
        finally:
            QApplication.restoreOverrideCursor()
        self.saved = saved
        if self._on_applied is not None:
            self._on_applied(saved.loaded)
        self.accept()


def screenshot(path: Path | str, ref: str = "ur3_t42") -> Path:
    """Open the dialog on a profile and save it as a PNG (the README's screenshot)."""
    from telesim_gui.core.config.registry import load_profile

    app = QApplication.instance() or QApplication(sys.argv[:1])
    dialog = LimitsDialog(load_profile(ref, deep=False))
    dialog.show()
    app.processEvents()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not dialog.grab().save(str(path)):
        raise OSError(f"{path}: the screenshot could not be written")
    dialog.close()
    return path


if __name__ == "__main__":  # python -m telesim_gui.ui.dialogs.limits_dialog resources/screenshots/limits-dialog.png
    print(f"wrote {screenshot(sys.argv[1] if len(sys.argv) > 1 else 'limits-dialog.png')}")
