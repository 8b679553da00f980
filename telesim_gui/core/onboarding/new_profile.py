"""`robot new`: draft a complete, valid profile for any fixed-base arm URDF.

Everything comes from the URDF and from asking the twin: the joints between base and TCP with
their limits and caps, the gripper joints below the wrist, a home above the task, a table and
a task layout sized to the reach, and a cube that fits the open gripper.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from telesim_gui.core import paths
from telesim_gui.core.config.checks import assemble_profile_model
from telesim_gui.core.config.loader import problems_from_validation
from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.model.urdf import UrdfError, UrdfModel, parse_urdf
from telesim_gui.core.onboarding.layout import design_layout
from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.gripper_geometry import largest_cube_between_fingers
from telesim_gui.core.twin.kinematics import DOWN, ArmKinematics
from telesim_gui.core.twin.reach import reach_radius
from telesim_gui.core.twin.transforms import quat_to_matrix
from telesim_gui.core.twin.world import TwinWorld

DEFAULT_CUBE = 0.05
TABLE_THICKNESS = 0.04
TABLE_TOP = 0.0  # the base sits on the table: most arms put their base link origin on the mount face


def model_reference(urdf: Path) -> str:
    """A scheme path when the URDF lives in a known package, so the profile travels between PCs."""
    urdf = urdf.resolve()
    for scheme in paths.SCHEMES:
        root = paths.scheme_root(scheme)
        if root is not None:
            try:
                return f"{scheme}:{urdf.relative_to(root.resolve()).as_posix()}"
            except ValueError:
                pass
    return str(urdf)


def _joint_entry(joint) -> dict:
    lower = joint.lower if joint.lower is not None else -math.pi
    upper = joint.upper if joint.upper is not None else math.pi
    velocity = joint.velocity if joint.velocity and joint.velocity > 0 else 1.0
    return {"name": joint.name, "lower": lower, "upper": upper, "velocity": velocity,
            "acceleration": round(min(4 * velocity, 15.0), 3)}


def _gripper_joints(model: UrdfModel, chain) -> list:
    """Movable joints hanging below the last arm joint: the gripper's."""
    below = {chain[-1].child}
    grew = True
    while grew:
        grew = False
        for j in model.joints.values():
            if j.parent in below and j.child not in below:
                below.add(j.child)
                grew = True
    arm = {j.name for j in chain}
    return [j for j in model.joints.values() if j.movable and j.parent in below and j.name not in arm]


def _sanitize(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name).strip("._-") or "robot"


def _draft(urdf: Path, model: UrdfModel, chain, grippers, tcp_link, base_link, name, reach, cube, layout=None,
           home=None, gripper_dirs=None) -> dict:
    joints = [_joint_entry(j) for j in chain]
    mid = [(j["lower"] + j["upper"]) / 2 for j in joints]
    top = TABLE_TOP
    table_x = (-0.3 * reach, 1.1 * reach)
    table = {"center": [round(sum(table_x) / 2, 3), 0.0, top - TABLE_THICKNESS / 2],
             "size": [round(table_x[1] - table_x[0], 3), round(2.2 * reach, 3), TABLE_THICKNESS]}
    if layout is None:
        cubes = [{"name": "front", "xy": [0.6 * reach, 0.0]}, {"name": "left", "xy": [0.4 * reach, 0.3 * reach]},
                 {"name": "right", "xy": [0.4 * reach, -0.3 * reach]}]
        target = [0.4 * reach, 0.0]
    else:
        cubes = [{"name": "front", "xy": list(layout.front)}, {"name": "left", "xy": list(layout.left)},
                 {"name": "right", "xy": list(layout.right)}]
        target = list(layout.target)
    gripper_entries = []
    for j in grippers:
        lo = j.lower if j.lower is not None else 0.0
        hi = j.upper if j.upper is not None else 0.0
        open_hi = True if gripper_dirs is None else gripper_dirs[j.name]
        gripper_entries.append({"name": j.name, "open": hi if open_hi else lo, "closed": lo if open_hi else hi,
                                "finger": j.name})
    gripper = ({"kind": "parallel", "joints": gripper_entries, "command_min": 0.0, "command_max": 1.0,
                "command_unit": "ratio", "force_limit_pct": 50.0} if gripper_entries else {"kind": "none"})
    return {
        "schema_version": 1,
        "name": name,
        "description": f"Drafted by `telesim-gui robot new` from {urdf.name}",
        "model": {"urdf": model_reference(urdf), "base": {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}},
        "arm": {"base_link": base_link, "tcp_link": tcp_link,
                "tcp_offset": {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]},
                "joints": joints, "home": [round(float(v), 4) for v in (home if home is not None else mid)]},
        "gripper": gripper,
        "safety": {
            "joint_margin": 0.05, "speed_scale": 1.0,
            "planes": [{"name": "table", "point": [0.0, 0.0, top], "normal": [0.0, 0.0, 1.0], "slow_band": 0.03}],
            "workspace": {"min": [round(-0.3 * reach, 3), round(-1.05 * reach, 3), top],
                          "max": [round(1.1 * reach, 3), round(1.05 * reach, 3), round(1.1 * reach, 3)]},
            "collision_world": {"include_table": True, "obstacles": []},
        },
        # The experimenter stands behind the arm facing its +x: SteamVR -z is forward, -x is left.
        "controller_mapping": {"axes": ["-z", "-x", "y"], "rotation": [0.0, 0.0, 0.0, 1.0], "origin": "headset",
                               "origin_offset": [0.0, 0.25, 0.0], "scale": 1.0},
        "input_filter": {"enabled": True, "min_cutoff": 2.0, "beta": 20.0, "d_cutoff": 1.0},
        "task": {"table": table, "cube_size": cube, "cube_mass": 0.03, "cubes": cubes,
                 "target": {"xy": target, "margin": 0.02}},
    }


def _validate(raw: dict, file: str) -> RobotProfile:
    from pydantic import ValidationError

    try:
        return RobotProfile.model_validate(raw)
    except ValidationError as exc:
        raise ProfileInvalid(problems_from_validation(exc, raw, file)) from None


def _opening_directions(world: TwinWorld, kin: ArmKinematics, grippers) -> dict[str, bool]:
    """For each gripper joint, True when its upper limit opens (moves the finger off the TCP axis)."""
    pos, quat = kin.tcp_pose()
    axis = quat_to_matrix(quat)[:, 2]
    out = {}
    for j in grippers:
        index = world.joint_index[j.name]
        dists = []
        for value in (j.lower or 0.0, j.upper or 0.0):
            p.resetJointState(world.robot, index, value, physicsClientId=world.cid)
            com = np.array(p.getLinkState(world.robot, index, computeForwardKinematics=True,
                                          physicsClientId=world.cid)[0])
            rel = com - pos
            dists.append(np.linalg.norm(rel - np.dot(rel, axis) * axis))
        out[j.name] = dists[1] >= dists[0]
    return out


def new_profile(urdf: Path, tcp_link: str, base_link: str | None = None, name: str | None = None) -> dict:
    """The raw profile dict for a URDF. Raises ProfileInvalid with what stops it."""
    file = display_path(urdf)
    try:
        model = parse_urdf(urdf)
    except UrdfError as exc:
        raise ProfileInvalid([Problem(file, "", str(exc))]) from None
    base_link = base_link or model.root_link
    for flag, link in (("--base-link", base_link), ("--tcp-link", tcp_link)):
        if link not in model.links:
            close = ", ".join(model.links[:12])
            raise ProfileInvalid([Problem(file, flag, f"no link '{link}' in the URDF (links: {close}…)")])
    try:
        chain = model.movable_chain(base_link, tcp_link)
    except ValueError as exc:
        raise ProfileInvalid([Problem(file, "--tcp-link", str(exc))]) from None
    if not chain:
        raise ProfileInvalid([Problem(file, "--tcp-link", f"no movable joint between {base_link} and {tcp_link}")])
    grippers = _gripper_joints(model, chain)
    name = _sanitize(name or model.name)
    rough_reach = sum(math.dist((0, 0, 0), j.xyz) for j in model.chain(base_link, tcp_link)) or 1.0

    draft = _draft(urdf, model, chain, grippers, tcp_link, base_link, name, rough_reach, DEFAULT_CUBE)
    profile = _validate(draft, file)
    assembled, errors = assemble_profile_model(profile, urdf.parent)
    if assembled.urdf_path is None:
        raise ProfileInvalid([Problem(file, f, m) for f, m in errors + assembled.errors])
    with TwinWorld(profile, assembled.urdf_path) as world:
        kin = ArmKinematics(world)
        reach = reach_radius(kin, samples=1500)
        dirs = _opening_directions(world, kin, grippers)
        # The layout's IK seeds from home: take one looking down over the reach first.
        above = (0.5 * reach, 0.0, 0.3 * reach)
        kin.home = kin.solve(above, approach=DOWN).q
        base_pos, _ = world.link_pose(base_link)
        cube_z = TABLE_TOP + DEFAULT_CUBE / 2
        layout = design_layout(kin, base_pos[:2], (1.0, 0.0), cube_z, DEFAULT_CUBE, reach)
        target_above = (layout.target[0], layout.target[1], cube_z + 0.2 * reach)
        home = kin.solve(target_above, approach=DOWN).q
        draft = _draft(urdf, model, chain, grippers, tcp_link, base_link, name, reach, DEFAULT_CUBE,
                       layout, home, dirs)
        profile = _validate(draft, file)
    # A fresh world: the fit is measured with the fingers' open values just found, at the final home.
    with TwinWorld(profile, assembled.urdf_path) as world:
        kin = ArmKinematics(world)
        fit = largest_cube_between_fingers(world, kin.tcp_pose(kin.home))
    if fit is not None and fit - 0.004 < DEFAULT_CUBE:
        draft["task"]["cube_size"] = max(0.01, math.floor((fit - 0.004) * 200) / 200)  # 5 mm steps
    return draft
