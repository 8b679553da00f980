"""Editing a profile's safety limits: a draft of the fields the limits dialog shows, checked by the
same code as `telesim-gui robot check`, and written back into the profile's YAML.

Why saving works the way it does:
- Built-in profiles (the package's robots/ folder) are replaced by every update, so they are never
  written: edits to one go to a user profile of the same file name in the user config folder,
  which the registry then prefers over the built-in.
- Before a file is overwritten, its bytes are copied to `<name>.yaml.<YYYYmmdd-HHMMSS>.bak` beside
  it, one per save, so any earlier setting of a study can be recovered. The registry only lists
  `*.yaml`, so backups never show up as profiles.
- Only the edited values change in the text; comments, key order and layout stay. When an edit
  cannot be made in place (see patch_yaml_text), the file is dumped whole, which loses its comments
  (the backup keeps them).
- A variant (`baxter:left`) is edited in its overlay, so the other variants keep their limits.
- What is written is every draft field that differs from the file as it is at save time; other
  fields of the file, even ones edited on disk after loading, are left as they are.
"""

from __future__ import annotations

import copy
import os
import re
import shutil
from dataclasses import asdict, dataclass, field
from datetime import datetime
from pathlib import Path

import yaml
from pydantic import ValidationError

from telesim_gui.core import paths
from telesim_gui.core.config.loader import (
    _field_path,
    deep_merge,
    parse_profile,
    problems_from_validation,
)
from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.config.safety import SafetyPlane
from telesim_gui.core.config.yaml_io import YamlSyntaxError, dump_yaml, read_yaml

Loc = tuple[str | int, ...]  # a field's place in the profile, as pydantic reports error locations
XYZ = "xyz"


class LimitsSaveError(Exception):
    """The limits could not be written; the message says which file and why."""


class BuiltinProfileProtected(LimitsSaveError):
    pass


@dataclass
class JointLimits:
    name: str
    lower: float
    upper: float
    velocity: float
    acceleration: float


@dataclass
class PlaneDraft:
    name: str
    point: list[float]
    normal: list[float]
    slow_band: float = SafetyPlane.model_fields["slow_band"].default
    enabled: bool = True


@dataclass
class LimitsDraft:
    """An editable copy of the safety-relevant fields of one profile; the limits dialog's model."""

    joints: list[JointLimits]
    joint_margin: float
    speed_scale: float
    planes: list[PlaneDraft]
    workspace_min: list[float]
    workspace_max: list[float]
    force_limit_pct: float

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> LimitsDraft:
        safety = profile.safety
        return cls(
            joints=[JointLimits(j.name, j.lower, j.upper, j.velocity, j.acceleration) for j in profile.arm.joints],
            joint_margin=safety.joint_margin,
            speed_scale=safety.speed_scale,
            planes=[PlaneDraft(p.name, list(p.point), list(p.normal), p.slow_band, p.enabled) for p in safety.planes],
            workspace_min=list(safety.workspace.min),
            workspace_max=list(safety.workspace.max),
            force_limit_pct=profile.gripper.force_limit_pct,
        )

    def add_plane(self) -> PlaneDraft:
        taken = {p.name for p in self.planes}
        number = len(self.planes) + 1
        while f"plane {number}" in taken:
            number += 1
        plane = PlaneDraft(f"plane {number}", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        self.planes.append(plane)
        return plane

    def remove_plane(self, index: int) -> None:
        del self.planes[index]

    # --- fields by location: a widget is bound to a Loc, and problems name the same Locs ------

    def _slot(self, loc: Loc):
        match loc:
            case ("arm", "joints", int(i), "lower" | "upper" | "velocity" | "acceleration" as key):
                return self.joints[i], key
            case ("safety", "joint_margin" | "speed_scale" as key):
                return self, key
            case ("gripper", "force_limit_pct"):
                return self, "force_limit_pct"
            case ("safety", "workspace", "min" | "max" as end, int(k)):
                return getattr(self, f"workspace_{end}"), k
            case ("safety", "planes", int(i), "point" | "normal" as key, int(k)):
                return getattr(self.planes[i], key), k
            case ("safety", "planes", int(i), "name" | "slow_band" | "enabled" as key):
                return self.planes[i], key
        raise KeyError(f"not an editable limit: {loc}")

    def get(self, loc: Loc):
        obj, key = self._slot(loc)
        return obj[key] if isinstance(key, int) else getattr(obj, key)

    def set(self, loc: Loc, value) -> None:
        obj, key = self._slot(loc)
        if isinstance(key, int):
            obj[key] = value
        else:
            setattr(obj, key, value)

    def fields(self) -> list[tuple[Loc, str]]:
        """Every editable location, with the word a message uses for it ("lower", "min.x")."""
        out: list[tuple[Loc, str]] = []
        for i in range(len(self.joints)):
            out += [(("arm", "joints", i, key), key) for key in ("lower", "upper", "velocity", "acceleration")]
        out += [(("safety", "joint_margin"), "joint_margin"), (("safety", "speed_scale"), "speed_scale"),
                (("gripper", "force_limit_pct"), "force_limit_pct")]
        for end in ("min", "max"):
            out += [(("safety", "workspace", end, k), f"{end}.{axis}") for k, axis in enumerate(XYZ)]
        for i in range(len(self.planes)):
            out += [(("safety", "planes", i, key), key) for key in ("name", "slow_band", "enabled")]
            for key in ("point", "normal"):
                out += [(("safety", "planes", i, key, k), key) for k in range(3)]
        return out

    def label(self, loc: Loc) -> str:
        """A location written as problems write it: 'safety.planes[0] (table).normal'."""
        named = {"arm": {"joints": [{"name": j.name} for j in self.joints]},
                 "safety": {"planes": [{"name": p.name} for p in self.planes]}}
        # The loader's own formatter, so that a problem's field and a widget's label cannot drift apart.
        return _field_path(loc, named)[0]


def field_problems(problems: list[Problem], draft: LimitsDraft) -> dict[Loc, list[str]]:
    """The messages that belong to each editable field.

    A problem on a field goes to that field. A problem on a group (a joint, a plane's normal, the
    workspace) goes to the group's fields its message names ("lower (1.0) must be below upper"),
    or to all of them when it names none ("must be a unit vector").
    """
    located = [(loc, mention, draft.label(loc)) for loc, mention in draft.fields()]
    out: dict[Loc, list[str]] = {}
    for problem in problems:
        if not problem.field:
            continue
        exact = [loc for loc, _, label in located if label == problem.field]
        inside = [(loc, mention) for loc, mention, label in located
                  if label.startswith(problem.field) and label[len(problem.field):][:1] in (".", "[")]
        named = [loc for loc, mention in inside if re.search(rf"(?<![\w.]){re.escape(mention)}(?![\w])", problem.message)]
        for loc in exact or named or [loc for loc, _ in inside]:
            out.setdefault(loc, []).append(problem.message)
    return out


# --- from a draft to the file that would be written -------------------------------------------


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


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _edited_item(raw_item, new: dict, old: dict | None) -> dict:
    """A list item as it is in the file, with only the keys whose value was edited rewritten."""
    item = copy.deepcopy(raw_item) if isinstance(raw_item, dict) else {}
    for key, value in new.items():
        if old is None or old.get(key) != value:
            item[key] = _plain(value)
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
    label = display_path(target) + (f" [variant {variant}]" if variant else "")
    try:  # the loader's own message for a file that no longer reads
        current = parse_profile(loaded.path, variant)
        source_text = loaded.path.read_text(encoding="utf-8")
        source_raw = read_yaml(loaded.path)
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


def _checked(cand: _Candidate, loaded: LoadedProfile, deep: bool) -> tuple[LoadedProfile | None, list[Problem]]:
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
    if deep:
        from telesim_gui.core.twin.checks import reach_problems

        problems = reach_problems(result, cand.label)
        if problems:
            return None, problems
    return result, []


def validate(draft: LimitsDraft, loaded: LoadedProfile, *, deep: bool = False) -> list[Problem]:
    """The problems `robot check` would print for the profile as edited (empty: valid).

    deep=False runs the structural and URDF checks (milliseconds, fit for every keystroke);
    deep=True also runs the twin's reach and cube-fit checks, as load_profile does (seconds).
    """
    try:
        cand = _candidate(draft, loaded)
    except _Unreadable as exc:
        return exc.problems
    return _checked(cand, loaded, deep)[1]


# --- writing -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SavedProfile:
    loaded: LoadedProfile  # the profile as saved, ready to hand to the running pipeline
    backup: Path | None = field(default=None)  # the previous file's copy, None if there was none

    @property
    def path(self) -> Path:
        return self.loaded.path


def save(draft: LimitsDraft, loaded: LoadedProfile, *, target: Path | None = None, deep: bool = True,
         now: datetime | None = None) -> SavedProfile:
    """Validate the edited profile, back up the file it replaces, and write it.

    target defaults to save_target(loaded). Raises ProfileInvalid with the same lines as
    `robot check` when the edit is invalid (nothing is written), BuiltinProfileProtected for a
    target in the built-in robots/ folder, LimitsSaveError when the file cannot be written.
    """
    target = Path(target) if target is not None else save_target(loaded)
    if is_builtin(target):
        raise BuiltinProfileProtected(f"{display_path(target)}: a built-in profile is never overwritten; "
                                      f"save to the user profile {save_target(loaded)} instead")
    try:
        cand = _candidate(draft, loaded, target)
    except _Unreadable as exc:
        raise ProfileInvalid(exc.problems) from None
    result, problems = _checked(cand, loaded, deep)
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


def _back_up(path: Path, now: datetime) -> Path | None:
    if not path.exists():
        return None
    stamp = now.strftime("%Y%m%d-%H%M%S")
    backup = path.with_name(f"{path.name}.{stamp}.bak")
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


# --- rewriting only the changed values of a YAML text --------------------------------------------


def patch_yaml_text(text: str, old: dict, new: dict) -> str | None:
    """`text` (which reads as `old`) with only the values that differ in `new` rewritten.

    Scalars and flow collections (`[0, 0, 1]`, `{name: table, ...}`) are replaced in place; keys
    new to a block mapping are inserted before its first key; block lists of flow items grow or
    shrink at the end. Anything else returns None, as does a result that does not read back as
    `new`: the caller then dumps the file whole.
    """
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    edits = _Edits(text)
    if root is None or not _patch(root, _plain(old), _plain(new), edits):
        return None
    out = text
    for start, end, replacement in sorted(edits, key=lambda e: (e[0], e[1]), reverse=True):
        out = out[:start] + replacement + out[end:]
    try:
        same = _plain(yaml.safe_load(out)) == _plain(new)
    except yaml.YAMLError:
        same = False
    return out if same else None


class _Edits(list):
    """(start, end, replacement) spans of one text, and the text, to look around a node."""

    def __init__(self, text: str):
        super().__init__()
        self.text = text


def _flow(value) -> str:
    # Dumped as a list member so strings get the quoting a flow context needs ("a, b" → 'a, b').
    text = yaml.safe_dump([value], default_flow_style=True, width=10**9, sort_keys=False, allow_unicode=True)
    return text.strip()[1:-1]


def _exact_end(node: yaml.Node) -> bool:
    """Whether a node's end mark is where its text ends (a block collection's runs into what follows)."""
    if isinstance(node, yaml.ScalarNode):
        return node.style not in ("|", ">")
    return bool(node.flow_style)


def _replace(node: yaml.Node, value, edits: _Edits) -> bool:
    if not _exact_end(node):
        return False
    edits.append((node.start_mark.index, node.end_mark.index, _flow(value)))
    return True


def _patch(node: yaml.Node, old, new, edits: _Edits) -> bool:
    if type(old) is type(new) and old == new:
        return True
    if isinstance(node, yaml.MappingNode) and isinstance(old, dict) and isinstance(new, dict):
        return _patch_mapping(node, old, new, edits)
    if isinstance(node, yaml.SequenceNode) and isinstance(old, list) and isinstance(new, list):
        return _patch_sequence(node, old, new, edits)
    return _replace(node, new, edits)


def _patch_mapping(node: yaml.MappingNode, old: dict, new: dict, edits: _Edits) -> bool:
    values = {k.value: v for k, v in node.value if isinstance(k, yaml.ScalarNode)}
    if set(values) != set(old) or not set(old) <= set(new):
        return _replace(node, new, edits)
    added = [key for key in new if key not in old]
    if added and node.flow_style:
        return _replace(node, new, edits)
    if not all(_patch(values[key], old[key], new[key], edits) for key in old):
        return False
    if added:
        first_key = node.value[0][0].start_mark
        indent = " " * first_key.column
        block = dump_yaml({key: new[key] for key in added}).splitlines()
        edits.append((first_key.index, first_key.index, "".join(line + "\n" + indent for line in block)))
    return True


def _patch_sequence(node: yaml.SequenceNode, old: list, new: list, edits: _Edits) -> bool:
    if len(old) == len(new):
        return all(_patch(n, o, v, edits) for n, o, v in zip(node.value, old, new, strict=True))
    if node.flow_style or not node.value or not all(_exact_end(n) for n in node.value):
        return _replace(node, new, edits)
    common = min(len(old), len(new))
    if not all(_patch(n, o, v, edits) for n, o, v in zip(node.value[:common], old[:common], new[:common], strict=True)):
        return False
    last_end = node.value[-1].end_mark.index
    if len(new) > len(old):
        indent = " " * node.start_mark.column
        edits.append((last_end, last_end, "".join(f"\n{indent}- {_flow(item)}" for item in new[common:])))
    elif common == 0:
        # `planes: []` on the key's line rather than a lone `[]` on the next one.
        key_line = edits.text[:node.start_mark.index].rstrip(" \n")
        if key_line.endswith(":"):
            edits.append((len(key_line), last_end, " []"))
        else:
            edits.append((node.start_mark.index, last_end, "[]"))
    else:
        edits.append((node.value[common - 1].end_mark.index, last_end, ""))
    return True
