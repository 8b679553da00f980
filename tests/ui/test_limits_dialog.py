"""The safety limits dialog, offscreen: bad values are marked on their field with the CLI's
message and cannot be saved; good ones are written with a backup and handed to on_applied;
Cancel changes nothing. Works on a copy of robots/ur3_t42.yaml in a temporary folder.
"""

from __future__ import annotations

import re
from datetime import datetime
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QTextDocument
from PySide6.QtWidgets import QDialog, QLabel

from telesim_gui.core import paths
from telesim_gui.core.config.limits_draft import LimitsDraft
from telesim_gui.core.config.limits_save import save
from telesim_gui.core.config.problems import display_path
from telesim_gui.core.config.registry import LoadedProfile, load_profile
from telesim_gui.ui.dialogs.limits_dialog import LimitsDialog, object_name

REPO = Path(__file__).resolve().parents[2]
UR3_YAML = REPO / "robots" / "ur3_t42.yaml"


@pytest.fixture
def applied() -> list[LoadedProfile]:
    return []


@pytest.fixture
def dialog(qtbot, ur3_copy, applied):
    dlg = LimitsDialog(load_profile(str(ur3_copy), deep=False), on_applied=applied.append)
    qtbot.addWidget(dlg)
    dlg.show()
    return dlg


def marked(dlg: LimitsDialog) -> dict[tuple, str]:
    return dlg.marked()


def lines(dlg: LimitsDialog) -> list[str]:
    return [dlg.problem_list.item(i).text() for i in range(dlg.problem_list.count())]


def test_widgets_show_the_profile_and_can_be_found_by_name(dialog):
    assert dialog.findChild(object, "arm.joints.2.upper").value() == pytest.approx(3.14159)
    assert dialog.findChild(object, "safety.planes.1.name").text() == "behind the base"
    assert dialog.findChild(object, "gripper.force_limit_pct").value() == 30.0
    assert dialog.joint_table.rowCount() == 6 and dialog.plane_table.rowCount() == 2
    assert marked(dialog) == {} and lines(dialog) == [] and dialog.save_button.isEnabled()


def test_a_lower_limit_above_the_upper_is_marked_on_both_and_blocks_saving(dialog, ur3_copy, applied, qtbot):
    before = ur3_copy.read_bytes()
    dialog.editor(("arm", "joints", 2, "lower")).setValue(3.5)
    message = "lower (3.5) must be below upper (3.14159)"
    assert marked(dialog) == {("arm", "joints", 2, "lower"): message, ("arm", "joints", 2, "upper"): message}
    assert lines(dialog) == [f"{display_path(ur3_copy)}: arm.joints[2] (elbow_joint): {message}"]
    assert not dialog.save_button.isEnabled()
    dialog.save_limits()  # refused even when called directly (Enter in a field)
    assert dialog.isVisible() and ur3_copy.read_bytes() == before and applied == []

    dialog.editor(("arm", "joints", 2, "lower")).setValue(-2.0)  # fixed: the marks go
    assert marked(dialog) == {} and dialog.save_button.isEnabled()


def test_a_plane_normal_of_zero_length_marks_that_normal(dialog):
    for k in range(3):
        dialog.editor(("safety", "planes", 0, "normal", k)).setValue(0.0)
    message = "must be a unit vector (its length is 0)"
    assert marked(dialog) == {("safety", "planes", 0, "normal", k): message for k in range(3)}
    assert lines(dialog)[0].endswith(f"safety.planes[0] (table).normal: {message}")


def test_a_velocity_cap_above_the_urdfs_is_marked_on_that_cell(dialog):
    dialog.editor(("arm", "joints", 0, "velocity")).setValue(5.0)
    assert marked(dialog) == {("arm", "joints", 0, "velocity"): "5.0 is above the URDF's limit 2.16"}
    cell = dialog.joint_table.cellWidget(0, 2)
    assert cell is dialog.editor(("arm", "joints", 0, "velocity")) and cell.objectName() == "arm.joints.0.velocity"


def test_a_negative_margin_typed_in_is_marked(dialog, qtbot):
    box = dialog.findChild(object, object_name(("safety", "joint_margin")))
    box.selectAll()
    qtbot.keyClicks(box, "-0.1")
    assert dialog.draft.joint_margin == -0.1
    assert "greater than or equal to 0" in marked(dialog)[("safety", "joint_margin")]
    assert not dialog.save_button.isEnabled()


def test_good_values_are_saved_with_a_backup_and_applied(dialog, ur3_copy, applied, qtbot):
    before = ur3_copy.read_bytes()
    dialog.editor(("safety", "joint_margin")).setValue(0.1)
    dialog.editor(("arm", "joints", 3, "velocity")).setValue(1.8)
    dialog.editor(("safety", "workspace", "max", 2)).setValue(0.5)
    dialog.editor(("gripper", "force_limit_pct")).setValue(25.0)
    dialog.editor(("safety", "planes", 1, "enabled")).setChecked(False)
    qtbot.mouseClick(dialog.findChild(object, "add-plane"), Qt.MouseButton.LeftButton)
    dialog.editor(("safety", "planes", 2, "point", 0)).setValue(0.5)
    dialog.editor(("safety", "planes", 2, "normal", 0)).setValue(-1.0)
    dialog.editor(("safety", "planes", 2, "normal", 2)).setValue(0.0)
    assert marked(dialog) == {}

    qtbot.mouseClick(dialog.save_button, Qt.MouseButton.LeftButton)

    assert dialog.result() == QDialog.DialogCode.Accepted
    assert len(applied) == 1 and applied[0].path == ur3_copy
    for profile in (applied[0].profile, load_profile(str(ur3_copy), deep=False).profile):
        assert profile.safety.joint_margin == 0.1
        assert profile.arm.joints[3].velocity == 1.8
        assert profile.safety.workspace.max == (0.55, 0.65, 0.5)
        assert profile.gripper.force_limit_pct == 25.0
        assert [(p.name, p.enabled) for p in profile.safety.planes] == [
            ("table", True), ("behind the base", False), ("plane 3", True)]
        assert profile.safety.planes[2].normal == (-1.0, 0.0, 0.0)
    backups = list(ur3_copy.parent.glob("ur3_t42.yaml.*.bak"))
    assert len(backups) == 1 and backups[0].read_bytes() == before
    assert dialog.saved.backup == backups[0]


def test_cancel_writes_nothing_and_applies_nothing(dialog, ur3_copy, applied, qtbot):
    before = ur3_copy.read_bytes()
    dialog.editor(("safety", "speed_scale")).setValue(0.5)
    dialog.editor(("arm", "joints", 0, "upper")).setValue(1.0)
    qtbot.mouseClick(dialog.findChild(object, "remove-plane-0"), Qt.MouseButton.LeftButton)
    qtbot.mouseClick(dialog.findChild(object, "cancel-limits"), Qt.MouseButton.LeftButton)
    assert dialog.result() == QDialog.DialogCode.Rejected
    assert ur3_copy.read_bytes() == before
    assert list(ur3_copy.parent.iterdir()) == [ur3_copy]
    assert applied == [] and dialog.saved is None


def test_removing_a_plane_removes_its_row(dialog):
    dialog.remove_plane(0)
    assert [p.name for p in dialog.draft.planes] == ["behind the base"]
    assert dialog.plane_table.rowCount() == 1
    assert dialog.findChild(object, "safety.planes.0.name").text() == "behind the base"
    with pytest.raises(KeyError):
        dialog.editor(("safety", "planes", 1, "name"))


def test_reach_problems_found_on_save_are_shown_and_nothing_is_written(dialog, ur3_copy, applied, qtbot):
    # The pan joint held near home (-1.57): valid limits, but the side cubes are out of reach.
    before = ur3_copy.read_bytes()
    dialog.editor(("arm", "joints", 0, "lower")).setValue(-1.7)
    dialog.editor(("arm", "joints", 0, "upper")).setValue(-1.4)
    assert dialog.save_button.isEnabled()
    qtbot.mouseClick(dialog.save_button, Qt.MouseButton.LeftButton)
    assert dialog.isVisible() and applied == [] and ur3_copy.read_bytes() == before
    assert any("out of the arm's reach" in line for line in lines(dialog))
    assert not dialog.save_button.isEnabled()


def test_a_built_in_profile_is_saved_to_the_user_folder(qtbot, applied):
    builtin_bytes = UR3_YAML.read_bytes()
    dlg = LimitsDialog(load_profile("ur3_t42", deep=False), on_applied=applied.append, deep_check=False)
    qtbot.addWidget(dlg)
    assert "built-in profile, never changed" in dlg.findChild(object, "limits-source").text()
    dlg.editor(("safety", "speed_scale")).setValue(0.7)
    dlg.save_limits()
    target = paths.user_robots_dir() / "ur3_t42.yaml"
    assert UR3_YAML.read_bytes() == builtin_bytes
    assert applied[0].path == target and applied[0].origin == "user"
    assert load_profile("ur3_t42", deep=False).profile.safety.speed_scale == 0.7


def _header(dlg: LimitsDialog) -> str:
    """The header as the experimenter reads it: its rich text rendered, tags gone."""
    doc = QTextDocument()
    doc.setHtml(dlg.findChild(QLabel, "limits-source").text())
    return doc.toPlainText()


def test_the_header_names_the_backup_with_its_real_time(qtbot, ur3_copy):
    first = LimitsDialog(load_profile(str(ur3_copy), deep=False), deep_check=False)
    qtbot.addWidget(first)
    header = _header(first)
    assert "..bak" not in header
    assert re.search(r"as ur3_t42\.yaml\.\d{8}-\d{6}\.bak \(named for the date and time of the save\)", header), header
    assert "Latest backup" not in header  # none yet
    loaded = load_profile(str(ur3_copy), deep=False)
    when = datetime(2026, 12, 17, 9, 12, 0)
    for _ in range(2):  # two saves in one second: the second backup is the -2 one
        save(LimitsDraft.from_profile(loaded.profile), loaded, deep=False, target=ur3_copy, now=when)
    again = LimitsDialog(load_profile(str(ur3_copy), deep=False), deep_check=False)
    qtbot.addWidget(again)
    assert "Latest backup: ur3_t42.yaml.20261217-091200-2.bak, saved 17 Dec 2026 at 09:12:00." in _header(again)
