"""Finding profiles: built-in ones in robots/, the user's in the OS config folder, or any file.

A reference is a name (`ur3_t42`), a name with a variant (`baxter:left`), or a path to a YAML
file. A user profile with the name of a built-in one takes its place, and the listing says so.

Loading checks what config can check on its own (structure, the URDF). The "deep" checks need the
twin (task within reach, cube fitting the gripper); the twin is a layer above config, so config
never imports it: a caller passes such a check in as `deep` (core/twin/profile_checks.py composes
the usual one, `load_checked_profile`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, TypeAlias

from telesim_gui.core import paths
from telesim_gui.core.config.loader import parse_profile
from telesim_gui.core.config.problems import Problem, ProfileInvalid, problem_file
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.config.yaml_io import YamlSyntaxError, read_yaml
from telesim_gui.core.config.yaml_limits import PROFILE_LIMITS
from telesim_gui.core.model.assemble import AssembledModel

DEFAULT_PROFILE = "ur3_t42"
Origin = Literal["built-in", "user", "file"]


@dataclass(frozen=True)
class ProfileEntry:
    name: str
    path: Path
    origin: Origin
    variants: tuple[str, ...] = ()
    shadows_builtin: bool = False


@dataclass
class LoadedProfile:
    profile: RobotProfile
    path: Path
    origin: Origin
    variant: str | None
    model: AssembledModel

    @property
    def label(self) -> str:
        return f"{self.profile.name}:{self.variant}" if self.variant else self.profile.name

    @property
    def urdf_path(self) -> Path:
        assert self.model.urdf_path is not None
        return self.model.urdf_path

    @property
    def problem_file(self) -> str:
        """The file as this profile's problems name it, with the variant."""
        return problem_file(self.path, self.variant)


ProfileCheck: TypeAlias = Callable[[LoadedProfile], list[Problem]]
"""A check that needs more than config knows (the twin's reach and cube fit), run after the
structural ones on a profile that passed them; empty when the profile is fine."""

DeepCheck: TypeAlias = ProfileCheck | Literal[False] | None  # what callers pass as `deep`; False: none


def deep_check(deep: DeepCheck) -> ProfileCheck | None:
    """The caller's deep check, or None when it asked for none (False or None).

    deep=True names no check, and config cannot pick the twin's by itself, so it is refused at
    once, before any file is read: a caller passing it fails alike for every profile, valid or not.
    """
    if deep is True:
        raise TypeError("deep=True names no check: pass the check itself "
                        "(deep=telesim_gui.core.twin.profile_checks.deep_problems) "
                        "or call load_checked_profile(ref) from that module")
    return deep or None


def _entries_in(folder: Path, origin: Origin) -> list[ProfileEntry]:
    entries = []
    if not folder.is_dir():
        return entries
    for path in sorted(folder.glob("*.yaml")):
        variants: tuple[str, ...] = ()
        try:
            raw = read_yaml(path, PROFILE_LIMITS)
            if isinstance(raw, dict) and isinstance(raw.get("variants"), dict):
                variants = tuple(raw["variants"])
        except (YamlSyntaxError, OSError):
            pass  # listed anyway: `robot check` on it will say what is wrong
        entries.append(ProfileEntry(path.stem, path, origin, variants))
    return entries


def list_profiles() -> list[ProfileEntry]:
    builtin = {e.name: e for e in _entries_in(paths.BUILTIN_ROBOTS_DIR, "built-in")}
    user = {e.name: e for e in _entries_in(paths.user_robots_dir(), "user")}
    merged = dict(builtin)
    for name, entry in user.items():
        merged[name] = ProfileEntry(entry.name, entry.path, "user", entry.variants, name in builtin)
    return [merged[n] for n in sorted(merged)]


def known_references() -> list[str]:
    """Every name a reference may use, variants too (`baxter`, `baxter:left`, …): what an unknown
    name's message lists, so a variant is never a guess."""
    return [ref for e in list_profiles() for ref in (e.name, *(f"{e.name}:{v}" for v in e.variants))]


def looks_like_path(ref: str) -> bool:
    return ref.endswith((".yaml", ".yml")) or "/" in ref or "\\" in ref


def resolve(ref: str | Path) -> tuple[Path, Origin, str | None]:
    """(file, origin, variant) for a reference; ProfileInvalid naming the reference if unknown."""
    ref = str(ref)
    if looks_like_path(ref):
        return Path(ref).expanduser(), "file", None
    name, _, variant = ref.partition(":")
    for entry in list_profiles():
        if entry.name == name:
            return entry.path, entry.origin, variant or None
    known = ", ".join(known_references()) or "none"
    raise ProfileInvalid([Problem(ref, "", f"no robot profile of that name (known: {known})")])


def checked_structure(path: Path, variant: str | None) -> tuple[RobotProfile, AssembledModel]:
    """One profile file (as one of its variants) validated and checked against its URDF; raises
    ProfileInvalid with the faults of both at once, where the file reads at all."""
    from telesim_gui.core.config.checks import check_against_model

    file = problem_file(path, variant)
    try:
        profile = parse_profile(path, variant)
    except ProfileInvalid as exc:
        if exc.readable is None:
            raise
        # The URDF's checks on what did validate, so its faults come out in the same pass.
        _, below = check_against_model(exc.readable, path, file)
        raise ProfileInvalid(exc.problems + [p for p in below if p not in exc.problems]) from None
    assembled, problems = check_against_model(profile, path, file)
    if problems:
        raise ProfileInvalid(problems)
    return profile, assembled


def load_profile(ref: str | Path = DEFAULT_PROFILE, *, deep: DeepCheck) -> LoadedProfile:
    """Load and validate a profile, then run `deep` on it (say, the twin's reach checks).

    `deep` has no default on purpose: a caller says whether the slow checks run (deep=False
    for none). Raises ProfileInvalid with every problem found, one line each.
    """
    check = deep_check(deep)
    path, origin, variant = resolve(ref)
    profile, assembled = checked_structure(path, variant)
    loaded = LoadedProfile(profile, path, origin, variant, assembled)
    problems = check(loaded) if check else []
    if problems:
        raise ProfileInvalid(problems)
    return loaded


def variant_problems(ref: str | Path) -> list[Problem]:
    """For a file checked without naming a variant (`robot check baxter`): the faults of each of
    its variants, structure and URDF, that the base profile does not have itself (those are said
    once, for the base). Empty when the reference names a variant or cannot be read at all."""
    try:
        path, _, variant = resolve(ref)
        raw = read_yaml(path, PROFILE_LIMITS) if variant is None and path.is_file() else None
    except (ProfileInvalid, YamlSyntaxError, OSError):
        return []  # the base's own check says what is wrong
    variants = raw.get("variants") if isinstance(raw, dict) else None
    if not isinstance(variants, dict) or not variants:
        return []
    base = _problems_of(path, None)
    # Said already: a fault the variant inherits from the base, or one the base's check names at
    # the same field in other words (a variant that is not a mapping: `variants.NAME`).
    said = {(p.field, p.message) for p in base} | {(p.file, p.field) for p in base}
    found = []
    for name in variants:
        if isinstance(name, str):
            found += [p for p in _problems_of(path, name) if not {(p.field, p.message), (p.file, p.field)} & said]
    return found


def _problems_of(path: Path, variant: str | None) -> list[Problem]:
    try:
        checked_structure(path, variant)
    except ProfileInvalid as exc:
        return exc.problems
    return []
