"""`robot new` on arms the project has never seen: the profiles it writes pass `robot check`."""

from __future__ import annotations

import json
import subprocess
import sys

import pybullet_data
import pytest
import yaml

ARMS = {
    "panda": ("franka_panda/panda.urdf", "panda_grasptarget", 7),
    "kuka_iiwa": ("kuka_iiwa/model.urdf", "lbr_iiwa_link_7", 7),
}


def cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "telesim_gui", *args], capture_output=True, text=True,
                          timeout=240, env=env)


@pytest.fixture(scope="module")
def drafted(tmp_path_factory):
    """Both drafts, written once for the module: each `robot new` asks the IK a few hundred times."""
    out = {}
    folder = tmp_path_factory.mktemp("drafts")
    for name, (urdf, tcp, _) in ARMS.items():
        path = folder / f"{name}.yaml"
        result = cli("robot", "new", "--urdf", f"{pybullet_data.getDataPath()}/{urdf}", "--tcp-link", tcp,
                     "--name", name, "--out", str(path))
        out[name] = (path, result)
    return out


@pytest.mark.parametrize("name", sorted(ARMS))
def test_robot_new_writes_a_profile_that_passes_check(drafted, name):
    path, result = drafted[name]
    assert result.returncode == 0, result.stderr
    assert path.is_file()
    check = cli("robot", "check", str(path), "--json")
    assert check.returncode == 0, check.stderr
    report = json.loads(check.stdout)
    assert report["valid"] is True
    assert report["dof"] == ARMS[name][2]
    assert report["reach_m"] > 0.5
    spots = {s["name"]: s for s in report["spots"]}
    assert all(s["reachable"] for s in spots.values()), spots
    # The study's layout: side cubes and target reachable gripper-down, the front one needs a tilt.
    assert spots["task.cubes[1] (left)"]["pointing_down"] and spots["task.cubes[2] (right)"]["pointing_down"]
    assert spots["task.target (tower of 3)"]["pointing_down"]
    assert not spots["task.cubes[0] (front)"]["pointing_down"]


def test_drafted_layout_is_an_isosceles_triangle_sized_to_reach(drafted):
    path, _ = drafted["panda"]
    raw = yaml.safe_load(path.read_text())
    cubes = {c["name"]: c["xy"] for c in raw["task"]["cubes"]}
    (_fx, fy), (lx, ly), (rx, ry) = cubes["front"], cubes["left"], cubes["right"]
    assert abs(fy) < 1e-9 and abs(lx - rx) < 1e-9 and abs(ly + ry) < 1e-9  # mirror images about +x
    assert raw["model"]["urdf"] == "pybullet_data:franka_panda/panda.urdf"  # portable between PCs
    gripper = raw["gripper"]
    assert gripper["kind"] == "parallel"
    assert {j["name"] for j in gripper["joints"]} == {"panda_finger_joint1", "panda_finger_joint2"}
    assert all(j["open"] > j["closed"] for j in gripper["joints"])  # Panda fingers open towards +


def test_robot_new_into_user_folder_is_listed(tmp_path):
    import os

    env = dict(os.environ, TELESIM_CONFIG_DIR=str(tmp_path / "cfg"))
    urdf, tcp, _ = ARMS["kuka_iiwa"]
    made = cli("robot", "new", "--urdf", f"{pybullet_data.getDataPath()}/{urdf}", "--tcp-link", tcp,
               "--name", "my_iiwa", env=env)
    assert made.returncode == 0, made.stderr
    assert (tmp_path / "cfg" / "robots" / "my_iiwa.yaml").is_file()
    listing = cli("robots", env=env)
    rows = {line.split()[0]: line for line in listing.stdout.splitlines()[1:]}
    assert {"ur3_t42", "baxter", "baxter:left", "my_iiwa"} <= set(rows)
    assert "[user]" in rows["my_iiwa"] and "[built-in]" in rows["ur3_t42"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--tcp-link", "no_such_link"), "--tcp-link: no link 'no_such_link'"),
        (("--tcp-link", "lbr_iiwa_link_7", "--base-link", "lbr_iiwa_link_7"), "no movable joint"),
    ],
)
def test_robot_new_bad_input_is_one_line_and_exit_2(tmp_path, args, needle):
    urdf = f"{pybullet_data.getDataPath()}/kuka_iiwa/model.urdf"
    result = cli("robot", "new", "--urdf", urdf, *args, "--out", str(tmp_path / "x.yaml"))
    assert result.returncode == 2
    assert needle in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_robot_new_on_a_file_that_is_not_urdf(tmp_path):
    bogus = tmp_path / "arm.urdf"
    bogus.write_text("<robot><link name='a'>")  # truncated XML
    result = cli("robot", "new", "--urdf", str(bogus), "--tcp-link", "a")
    assert result.returncode == 2
    assert "arm.urdf" in result.stderr and "not valid XML" in result.stderr
    assert "Traceback" not in result.stderr
