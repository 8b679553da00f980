"""Checking an edited LimitsDraft the way `telesim-gui robot check` does, and writing it back into
the profile's YAML.

Why saving works the way it does:
- Built-in profiles (the package's robots/ folder) are replaced by every update, so they are never
  written: edits to one go to a user profile of the same file name in the user config folder,
  which the registry then prefers over the built-in.
- Before a file is overwritten, its bytes are copied to `<name>.yaml.<YYYYmmdd-HHMMSS>.bak` beside
  it, one per save, so any earlier setting of a study can be recovered. The registry only lists
  `*.yaml`, so backups never show up as profiles.
- Only the edited values change in the text; comments, key order and layout stay. When an edit
  cannot be made in place (see yaml_io.patch_yaml_text), the file is dumped whole, which loses its
  comments (the backup keeps them).
- A variant (`baxter:left`) is edited in its overlay, so the other variants keep their limits.
- What is written is every draft field that differs from the file as it is at save time; other
  fields of the file, even ones edited on disk after loading, are left as they are.
- The twin's checks (reach, cube fit) are the caller's `deep` argument, as for load_profile:
  config is the layer below the twin and never imports it.
"""

from __future__ import annotations

import copy
import os
import shutil
from dataclasses import asdict, dataclass, field
from datetime import datetime
from pathlib import Path

from pydantic import ValidationError

from telesim_gui.core import paths
from telesim_gui.core.config.limits_draft import LimitsDraft, Loc
from telesim_gui.core.config.loader import deep_merge, parse_profile, problems_from_validation
from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path, problem_file
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.config.registry import DeepCheck, LoadedProfile, ProfileCheck, deep_check
from telesim_gui.core.config.yaml_io import (
    YamlSyntaxError,
    dump_yaml,
    patch_yaml_text,
    plain_data,
    read_yaml_text,
)
from telesim_gui.core.config.yaml_limits import PROFILE_LIMITS


class LimitsSaveError(Exception):
    """The limits could not be written; the message says which file and why."""


class BuiltinProfileProtected(LimitsSaveError):
    pass


def is_builtin(path: Path) -> bool:
    return Path(path).resolve().is_relative_to(paths.BUILTIN_ROBOTS_DIR.resolve())


def save_target(loaded: LoadedProfile) -> Path:
    """Where saving this profile writes: the file itself, or a user copy of a built-in one."""
    if is_builtin(loaded.path):
        return paths.user_robots_dir() / loaded.path.name
    return loaded.path


@dataclass
class _Candidate:
    target: Path
    label: str  # the file as problems name it, with the variant as the loader writes it
    source_text: str
    source_raw: dict
    file_raw: dict  # what would be written
    effective_raw: dict  # what is validated: file_raw with the variant merged in


class _Unreadable(Exception):
    def __init__(self, problems: list[Problem]):
        self.problems = problems


def _edited_item(raw_item, new: dict, old: dict | None) -> dict:
    """A list item as it is in the file, with only the keys whose value was edited rewritten."""
    item = copy.deepcopy(raw_item) if isinstance(raw_item, dict) else {}
    for key, value in new.items():
        if old is None or old.get(key) != value:
            item[key] = plain_data(value)
    return item


def _edits(draft: LimitsDraft, original: LimitsDraft, raw: dict) -> list[tuple[Loc, object]]:
    """(location, value) for each edited part; a list is set whole, as a variant overlay replaces lists."""
    edits: list[tuple[Loc, object]] = []
    if draft.joints != original.joints:
        raw_joints = raw["arm"]["joints"]
        edits.append((("arm", "joints"), [_edited_item(raw_joints[i], asdict(j), asdict(original.joints[i]))
                                          for i, j in enumerate(draft.joints)]))
    if draft.planes != original.planes:
        raw_planes = raw["safety"].get("planes") or []
        planes = []
        for i, plane in enumerate(draft.planes):
            old = asdict(original.planes[i]) if i < len(original.planes) else None
            planes.append(_edited_item(raw_planes[i] if i < len(raw_planes) else None, asdict(plane), old))
        edits.append((("safety", "planes"), planes))
    for end in ("min", "max"):
        if getattr(draft, f"workspace_{end}") != getattr(original, f"workspace_{end}"):
            edits.append((("safety", "workspace", end), list(getattr(draft, f"workspace_{end}"))))
    for loc, name in ((("safety", "joint_margin"), "joint_margin"), (("safety", "speed_scale"), "speed_scale"),
                      (("gripper", "force_limit_pct"), "force_limit_pct")):
        if getattr(draft, name) != getattr(original, name):
            edits.append((loc, getattr(draft, name)))
    return edits


def _set_in(raw: dict, loc: Loc, value) -> None:
    node = raw
    for key in loc[:-1]:
        if not isinstance(node.get(key), dict):
            node[key] = {}
        node = node[key]
    node[loc[-1]] = value


def _candidate(draft: LimitsDraft, loaded: LoadedProfile, target: Path | None = None) -> _Candidate:
    target = Path(target) if target is not None else save_target(loaded)
    variant = loaded.variant
    label = problem_file(target, variant)
    try:  # the loader's own message for a file that no longer reads
        current = parse_profile(loaded.path, variant)
        source_text, source_raw = read_yaml_text(loaded.path, PROFILE_LIMITS)
    except ProfileInvalid as exc:
        raise _Unreadable(exc.problems) from None
    except (OSError, YamlSyntaxError) as exc:  # it changed between two reads
        raise _Unreadable([Problem(display_path(loaded.path), "", f"cannot be read ({exc})")]) from None
    on_disk = LimitsDraft.from_profile(current)
    if [j.name for j in on_disk.joints] != [j.name for j in draft.joints]:
        raise _Unreadable([Problem(display_path(loaded.path), "arm.joints",
                                   "lists other joints than the profile being edited; load it again")])
    effective = deep_merge(source_raw, source_raw["variants"][variant]) if variant else source_raw
    file_raw = copy.deepcopy(source_raw)
    prefix: Loc = ("variants", variant) if variant else ()
    # Against the file as it is now, not as it was loaded: the values the draft shows are written
    # (live edits made in the panels since loading included), anything else edited on disk stays.
    for loc, value in _edits(draft, on_disk, effective):
        _set_in(file_raw, prefix + loc, value)
    effective = deep_merge(file_raw, file_raw["variants"][variant]) if variant else file_raw
    return _Candidate(target, label, source_text, source_raw, file_raw, effective)


def _checked(cand: _Candidate, loaded: LoadedProfile,
             check: ProfileCheck | None) -> tuple[LoadedProfile | None, list[Problem]]:
    """The candidate through the loader's checks, in the order load_profile runs them."""
    from telesim_gui.core.config.checks import check_against_model

    try:
        profile = RobotProfile.model_validate(cand.effective_raw)
    except ValidationError as exc:
        return None, problems_from_validation(exc, cand.effective_raw, cand.label)
    assembled, problems = check_against_model(profile, cand.target, cand.label)
    if problems:
        return None, problems
    in_user_folder = cand.target.resolve().is_relative_to(paths.user_robots_dir().resolve())
    origin = "user" if in_user_folder else loaded.origin
    result = LoadedProfile(profile, cand.target, origin, loaded.variant, assembled)
    problems = check(result) if check else []  # result.problem_file is cand.label
    if problems:
        return None, problems
    return result, []


def validate(draft: LimitsDraft, loaded: LoadedProfile, *, deep: DeepCheck = None) -> list[Problem]:
    """The problems `robot check` would print for the profile as edited (empty: valid).

    Without `deep` it runs the structural and URDF checks (milliseconds, fit for every
    keystroke); deep=core.twin.profile_checks.deep_problems also runs the twin's reach and
    cube-fit checks, as `robot check` does (seconds).
    """
    check = deep_check(deep)
    try:
        cand = _candidate(draft, loaded)
    except _Unreadable as exc:
        return exc.problems
    return _checked(cand, loaded, check)[1]


# --- writing -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SavedProfile:
    loaded: LoadedProfile  # the profile as saved, ready to hand to the running pipeline
    backup: Path | None = field(default=None)  # the previous file's copy, None if there was none

    @property
    def path(self) -> Path:
        return self.loaded.path


def save(draft: LimitsDraft, loaded: LoadedProfile, *, deep: DeepCheck, target: Path | None = None,
         now: datetime | None = None) -> SavedProfile:
    """Validate the edited profile (`deep`: the twin's checks, or False), back up the file it
    replaces, and write it.

    `deep` has no default so that no caller skips the reach check without saying so. target
    defaults to save_target(loaded). Raises ProfileInvalid with the same lines as `robot check`
    when the edit is invalid (nothing is written), BuiltinProfileProtected for a target in the
    built-in robots/ folder, LimitsSaveError when the file cannot be written.
    """
    check = deep_check(deep)
    target = Path(target) if target is not None else save_target(loaded)
    if is_builtin(target):
        raise BuiltinProfileProtected(f"{display_path(target)}: a built-in profile is never overwritten; "
                                      f"save to the user profile {save_target(loaded)} instead")
    try:
        cand = _candidate(draft, loaded, target)
    except _Unreadable as exc:
        raise ProfileInvalid(exc.problems) from None
    result, problems = _checked(cand, loaded, check)
    if problems:
        raise ProfileInvalid(problems)
    text = patch_yaml_text(cand.source_text, cand.source_raw, cand.file_raw)
    if text is None:
        text = dump_yaml(cand.file_raw, header=_leading_comments(cand.source_text))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        backup = _back_up(target, now or datetime.now())
        scratch = target.with_name(f".{target.name}.saving")
        scratch.write_text(text, encoding="utf-8")
        os.replace(scratch, target)  # a crash mid-write leaves the old file, never half a new one
    except OSError as exc:
        raise LimitsSaveError(f"{display_path(target)}: cannot be written ({exc.strerror or exc})") from None
    return SavedProfile(result, backup)


BACKUP_STAMP = "%Y%m%d-%H%M%S"  # the time of the save, to the second, in the backup's name


def backup_name(path: Path, when: datetime) -> str:
    """The name the file's backup gets when it is replaced at `when` (a second's twin adds -2…)."""
    return f"{path.name}.{when.strftime(BACKUP_STAMP)}.bak"


def _back_up(path: Path, now: datetime) -> Path | None:
    if not path.exists():
        return None
    stamp = now.strftime(BACKUP_STAMP)
    backup = path.with_name(backup_name(path, now))
    count = 1
    while backup.exists():  # two saves within one second keep both previous files
        count += 1
        backup = path.with_name(f"{path.name}.{stamp}-{count}.bak")
    shutil.copy2(path, backup)
    return backup


def _leading_comments(text: str) -> str:
    lines = []
    for line in text.splitlines(keepends=True):
        if not line.startswith("#"):
            break
        lines.append(line)
    return "".join(lines)
