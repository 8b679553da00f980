"""`robot check` says every problem of a file in one pass, where the file reads at all: an unknown
key no longer hides the joint names the same file gets wrong (they came out only once the key
was fixed). A fault in a part that has a default is set aside for the URDF's checks; one in a
required part is not guessed around.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from telesim_gui.cli import main
from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import load_profile

REPO = Path(__file__).resolve().parents[2]


def ur3_raw() -> dict:
    return yaml.safe_load((REPO / "robots" / "ur3_t42.yaml").read_text(encoding="utf-8"))


def write(tmp_path: Path, raw: dict) -> Path:
    path = tmp_path / "my_ur3.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def lines_of(path: Path) -> list[str]:
    with pytest.raises(ProfileInvalid) as caught:
        load_profile(path, deep=False)
    return [str(p) for p in caught.value.problems]


def test_robot_check_reports_an_unknown_key_and_the_wrong_joint_names_together(tmp_path, capsys):
    """The finding: only the unknown key came out; the joints only after it was fixed."""
    raw = ur3_raw()
    raw["colour_scheme"] = "dark"
    raw["arm"]["joints"][1]["name"] = "shoulder_lift"
    raw["arm"]["joints"][3]["name"] = "wrist1_joint"
    path = write(tmp_path, raw)
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    file = str(path)
    assert err[0].startswith(f"{file}: colour_scheme: unknown key")
    assert f"{file}: arm.joints[1] (shoulder_lift).name: no joint 'shoulder_lift' in the URDF" in err
    assert f"{file}: arm.joints[3] (wrist1_joint).name: no joint 'wrist1_joint' in the URDF" in err
    assert all(line.startswith(f"{file}: ") for line in err), err


def test_a_nested_unknown_key_and_a_limit_wider_than_the_urdf_come_out_together(tmp_path):
    raw = ur3_raw()
    raw["arm"]["joints"][2]["max_torque"] = 50  # unknown, inside a list item
    raw["arm"]["joints"][2]["upper"] = 9.0  # wider than the URDF's ±π
    problems = lines_of(write(tmp_path, raw))
    assert any("arm.joints[2] (elbow_joint).max_torque: unknown key" in p for p in problems), problems
    assert any("arm.joints[2] (elbow_joint).upper: 9.0 is above the URDF's limit" in p for p in problems), problems


def test_a_fault_in_a_part_with_a_default_does_not_hide_the_urdf_checks(tmp_path):
    raw = ur3_raw()
    raw["view"] = {"triangle_budget": 10}  # below the 2,000 minimum; view has a default
    raw["arm"]["tcp_link"] = "t42_tpc"
    problems = lines_of(write(tmp_path, raw))
    assert any(p.endswith("view.triangle_budget: Input should be greater than or equal to 2000 (got 10)")
               for p in problems), problems
    assert any("arm.tcp_link: no link 't42_tpc' in the URDF" in p for p in problems), problems


def test_a_fault_in_a_required_part_is_said_alone_not_guessed_around(tmp_path):
    raw = ur3_raw()
    raw["arm"]["joints"][2]["velocity"] = "fast"  # arm is required: the URDF checks would guess
    raw["arm"]["joints"][1]["name"] = "shoulder_lift"
    problems = lines_of(write(tmp_path, raw))
    assert len(problems) == 1 and "arm.joints[2] (elbow_joint).velocity" in problems[0], problems


def test_a_joint_check_does_not_wait_for_an_unrelated_one(tmp_path):
    """A wrong rest joint used to switch off the chain checks (joints missing from the list)."""
    raw = ur3_raw()
    raw["model"]["rest_joints"] = {"no_such_joint": 0.0}
    del raw["arm"]["joints"][4]  # wrist_2_joint: between base and TCP, no longer listed
    raw["arm"]["home"] = raw["arm"]["home"][:5]
    problems = lines_of(write(tmp_path, raw))
    assert any("model.rest_joints.no_such_joint: no movable joint" in p for p in problems), problems
    assert any("arm.joints: joint 'wrist_2_joint' between" in p and "is not listed" in p for p in problems), problems


def test_robot_check_of_a_file_checks_its_variants_and_says_a_base_fault_once(tmp_path, capsys):
    """A variant's wrong joint used to pass `robot check baxter` unseen (only `baxter:left` said it);
    a fault of the base, which every variant inherits, is said once, for the base."""
    text = (REPO / "robots" / "baxter.yaml").read_text(encoding="utf-8")
    assert text.count("name: left_s1,") == 1
    path = tmp_path / "baxter.yaml"
    path.write_text(text.replace("name: left_s1,", "name: left_s9,") + "colour: red\n", encoding="utf-8")
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if "colour" in line] == [f"{path}: colour: unknown key (known keys: "
                                                          "schema_version, name, description, model, arm, gripper, "
                                                          "safety, controller_mapping, input_filter, task, outputs, "
                                                          "view, variants)"]
    assert f"{path} [variant left]: arm.joints[1] (left_s9).name: no joint 'left_s9' in the URDF" in err


def test_the_shipped_profiles_and_their_variants_check_clean():
    from telesim_gui.core.config.registry import variant_problems

    assert variant_problems("baxter") == [] and variant_problems("ur3_t42") == []
