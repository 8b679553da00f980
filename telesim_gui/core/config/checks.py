"""Checks of a structurally valid profile against its URDF: names, limits, meshes.

Each failure is a Problem naming the profile field, so the fix is obvious: a joint that is not in
the URDF, a limit wider than the URDF's, a mesh file that is not on disk.
"""

from __future__ import annotations

from pathlib import Path

from telesim_gui.core import paths
from telesim_gui.core.config.problems import Problem
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.model.assemble import AssembledModel, MountSpec, assemble
from telesim_gui.core.model.urdf import UrdfModel

LIMIT_TOLERANCE = 1e-6
MAX_MESH_LINES = 5


def assemble_profile_model(profile: RobotProfile, profile_dir: Path) -> tuple[AssembledModel, list[tuple[str, str]]]:
    """Resolve the model paths of a profile and build its merged URDF."""
    errors: list[tuple[str, str]] = []
    try:
        urdf = paths.resolve_model_path(profile.model.urdf, profile_dir)
    except paths.UnresolvedPath as exc:
        return AssembledModel(None, None, errors=[("model.urdf", str(exc))]), errors
    mounts = []
    for i, att in enumerate(profile.model.attachments):
        try:
            att_path = paths.resolve_model_path(att.urdf, profile_dir)
        except paths.UnresolvedPath as exc:
            errors.append((f"model.attachments[{i}].urdf", str(exc)))
            continue
        mounts.append(MountSpec(att_path, att.parent_link, att.mount.xyz, att.mount.rpy))
    return assemble(profile.name, urdf, mounts), errors


def _joint_checks(profile: RobotProfile, model: UrdfModel, file: str) -> list[Problem]:
    problems = []
    arm = profile.arm
    for name, value in profile.model.rest_joints.items():
        field = f"model.rest_joints.{name}"
        joint = model.joints.get(name)
        if joint is None or not joint.movable:
            problems.append(Problem(file, field, f"no movable joint '{name}' in the model"))
        elif joint.lower is not None and joint.upper is not None and not joint.lower <= value <= joint.upper:
            problems.append(Problem(file, field, f"{value} is outside the URDF's limits [{joint.lower}, {joint.upper}]"))
    for link in profile.model.link_colours:
        if link != "*" and link not in model.links:
            problems.append(Problem(file, f"model.link_colours.{link}", f"no link '{link}' in the model"))
    for field, link in (("arm.base_link", arm.base_link), ("arm.tcp_link", arm.tcp_link)):
        if link not in model.links:
            problems.append(Problem(file, field, f"no link '{link}' in the URDF"))
    chain = None
    if arm.base_link in model.links and arm.tcp_link in model.links:  # the rest is said either way
        try:
            chain = model.movable_chain(arm.base_link, arm.tcp_link)
        except ValueError as exc:
            problems.append(Problem(file, "arm.tcp_link", str(exc)))
    for i, joint in enumerate(arm.joints):
        field = f"arm.joints[{i}] ({joint.name})"
        urdf_joint = model.joints.get(joint.name)
        if urdf_joint is None:
            problems.append(Problem(file, f"{field}.name", f"no joint '{joint.name}' in the URDF"))
            continue
        if not urdf_joint.movable:
            problems.append(Problem(file, f"{field}.name", f"'{joint.name}' is a {urdf_joint.type} joint, not a movable one"))
            continue
        if chain is not None and joint.name not in [j.name for j in chain]:
            problems.append(Problem(file, f"{field}.name", f"'{joint.name}' is not between {arm.base_link} and {arm.tcp_link}"))
        if urdf_joint.lower is not None and joint.lower < urdf_joint.lower - LIMIT_TOLERANCE:
            problems.append(Problem(file, f"{field}.lower", f"{joint.lower} is below the URDF's limit {urdf_joint.lower}"))
        if urdf_joint.upper is not None and joint.upper > urdf_joint.upper + LIMIT_TOLERANCE:
            problems.append(Problem(file, f"{field}.upper", f"{joint.upper} is above the URDF's limit {urdf_joint.upper}"))
        if urdf_joint.velocity and joint.velocity > urdf_joint.velocity + LIMIT_TOLERANCE:
            problems.append(Problem(file, f"{field}.velocity", f"{joint.velocity} is above the URDF's limit {urdf_joint.velocity}"))
    if chain is not None:
        listed = set(arm.joint_names)
        ordered = [j.name for j in chain]
        for name in ordered:
            if name not in listed:
                problems.append(Problem(file, "arm.joints", f"joint '{name}' between {arm.base_link} and {arm.tcp_link} is not listed"))
        if listed.issuperset(ordered) and [n for n in arm.joint_names if n in ordered] != ordered:
            problems.append(Problem(file, "arm.joints", f"must be in chain order from the base: {', '.join(ordered)}"))
    return problems


def _gripper_checks(profile: RobotProfile, model: UrdfModel, file: str) -> list[Problem]:
    problems = []
    for i, gj in enumerate(profile.gripper.joints):
        field = f"gripper.joints[{i}] ({gj.name})"
        urdf_joint = model.joints.get(gj.name)
        if urdf_joint is None or not urdf_joint.movable:
            problems.append(Problem(file, f"{field}.name", f"no movable joint '{gj.name}' in the model"))
            continue
        for key in ("open", "closed"):
            value = getattr(gj, key)
            lo, hi = urdf_joint.lower, urdf_joint.upper
            if lo is not None and hi is not None and not lo - LIMIT_TOLERANCE <= value <= hi + LIMIT_TOLERANCE:
                problems.append(Problem(file, f"{field}.{key}", f"{value} is outside the URDF's limits [{lo}, {hi}]"))
        if gj.name in profile.arm.joint_names:
            problems.append(Problem(file, f"{field}.name", "is also an arm joint"))
    if profile.gripper.kind == "t42":
        for finger in profile.gripper.offsets:
            if finger not in ("left", "right"):
                problems.append(Problem(file, f"gripper.offsets.{finger}", "a T42 has fingers 'left' and 'right'"))
    return problems


def check_against_model(profile: RobotProfile, profile_path: Path, file: str) -> tuple[AssembledModel, list[Problem]]:
    assembled, errors = assemble_profile_model(profile, profile_path.parent)
    problems = [Problem(file, field, msg) for field, msg in errors + assembled.errors]
    for which, uri, path in assembled.missing_meshes[:MAX_MESH_LINES]:
        problems.append(Problem(file, which, f"mesh file '{uri}' not found (looked for {path})"))
    extra = len(assembled.missing_meshes) - MAX_MESH_LINES
    if extra > 0:
        problems.append(Problem(file, "model.urdf", f"and {extra} more missing mesh files"))
    problems += [Problem(file, field, msg) for field, msg in profile.task.off_table()]
    if profile.model.srdf:
        from telesim_gui.core.model.srdf import SrdfError, disabled_pairs

        try:
            disabled_pairs(profile, profile_path.parent)
        except (SrdfError, paths.UnresolvedPath) as exc:
            problems.append(Problem(file, "model.srdf", str(exc)))
    if assembled.model is not None:
        problems += _joint_checks(profile, assembled.model, file)
        problems += _gripper_checks(profile, assembled.model, file)
    return assembled, problems
