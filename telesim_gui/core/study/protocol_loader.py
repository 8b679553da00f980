"""From a protocol reference to a validated Protocol, or every Problem in it: never a traceback.

A reference is a name (`telesim-paper`) looked up in the user's protocols folder, then the
built-in resources/protocols/; or a path to a YAML file. Errors read like the robot profiles'
(config/loader.py): one line per mistake, naming the file and the field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import ValidationError

from telesim_gui.core import paths
from telesim_gui.core.config.loader import problems_from_validation, readable_part
from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path
from telesim_gui.core.config.registry import known_references, list_profiles, looks_like_path
from telesim_gui.core.config.yaml_io import YamlSyntaxError, read_yaml
from telesim_gui.core.config.yaml_limits import PROTOCOL_LIMITS
from telesim_gui.core.study.protocol import Protocol

DEFAULT_PROTOCOL = "telesim-paper"
Origin = Literal["built-in", "user", "file"]


class ProtocolInvalid(ProfileInvalid):
    """A protocol failed to load; `problems` holds every line to show. A ProfileInvalid, so the
    command line's 'bad input → exit 2, one line per problem' handling covers it too."""


@dataclass(frozen=True)
class ProtocolEntry:
    name: str
    path: Path
    origin: Origin


def builtin_protocols_dir() -> Path:
    return paths.RESOURCES_DIR / "protocols"


def user_protocols_dir() -> Path:
    return paths.user_config_dir() / "protocols"


def list_protocols() -> list[ProtocolEntry]:
    """Built-in and user protocols by name; a user file of a built-in's name takes its place."""
    found: dict[str, ProtocolEntry] = {}
    for folder, origin in ((builtin_protocols_dir(), "built-in"), (user_protocols_dir(), "user")):
        if folder.is_dir():
            for path in sorted(folder.glob("*.yaml")):
                found[path.stem] = ProtocolEntry(path.stem, path, origin)  # type: ignore[arg-type]
    return [found[name] for name in sorted(found)]


def resolve_protocol(ref: str | Path) -> Path:
    ref = str(ref)
    if looks_like_path(ref):
        return Path(ref).expanduser()
    for entry in list_protocols():
        if entry.name == ref:
            return entry.path
    known = ", ".join(e.name for e in list_protocols()) or "none"
    raise ProtocolInvalid([Problem(ref, "", f"no study protocol of that name (known: {known})")])


def _problems(exc: ValidationError, raw, file: str) -> list[Problem]:
    return problems_from_validation(exc, raw, file, root=Protocol)


def _robot_problems(protocol: Protocol, folder: Path, file: str) -> list[Problem]:
    """Each condition's robot must name a profile that exists (and its variant, if it has one).
    Profile paths are taken relative to the protocol's folder and rewritten as absolute ones."""
    profiles = {entry.name: entry for entry in list_profiles()}
    problems = []
    for index, condition in enumerate(protocol.conditions):
        field = f"conditions[{index}] ({condition.name}).robot"
        if looks_like_path(condition.robot):
            path = Path(condition.robot).expanduser()
            path = path if path.is_absolute() else (folder / path).resolve()
            if not path.is_file():
                problems.append(Problem(file, field, f"robot profile file not found: {display_path(path)}"))
            else:
                condition.robot = str(path)
            continue
        name, _, variant = condition.robot.partition(":")
        entry = profiles.get(name)
        if entry is None:
            problems.append(Problem(file, field, f"no robot profile '{name}' (known: {', '.join(known_references()) or 'none'})"))
        elif variant and variant not in entry.variants:
            problems.append(Problem(file, field, f"robot profile '{name}' has no variant '{variant}' "
                                                 f"(known: {', '.join(entry.variants) or 'none'})"))
    return problems


def parse_protocol(path: Path | str) -> Protocol:
    """Read and validate one protocol file's structure. Raises ProtocolInvalid."""
    path = Path(path)
    file = display_path(path)
    if not path.is_file():
        raise ProtocolInvalid([Problem(file, "", "file not found")])
    try:
        raw = read_yaml(path, PROTOCOL_LIMITS)
    except YamlSyntaxError as exc:
        raise ProtocolInvalid([Problem(file, f"line {exc.line}" if exc.line else "", str(exc))]) from None
    except OSError as exc:
        raise ProtocolInvalid([Problem(file, "", f"cannot be read ({exc.strerror})")]) from None
    if not isinstance(raw, dict):
        raise ProtocolInvalid([Problem(file, "", "must be a YAML mapping (name, conditions, order, …)")])
    try:
        return Protocol.model_validate(raw)
    except ValidationError as exc:
        raise ProtocolInvalid(_problems(exc, raw, file), readable_part(raw, exc, root=Protocol)) from None


def load_protocol(ref: str | Path = DEFAULT_PROTOCOL, *, check_robots: bool = True) -> Protocol:
    """A validated protocol by name or file; ProtocolInvalid with every problem found otherwise."""
    path = resolve_protocol(ref)
    try:
        protocol = parse_protocol(path)
    except ProtocolInvalid as exc:
        if not check_robots or exc.readable is None:
            raise
        # The robots of what did validate, so a wrong profile name comes out in the same pass.
        below = _robot_problems(exc.readable, path.resolve().parent, display_path(path))
        raise ProtocolInvalid(exc.problems + below, exc.readable) from None
    if check_robots:
        problems = _robot_problems(protocol, path.resolve().parent, display_path(path))
        if problems:
            raise ProtocolInvalid(problems)
    return protocol
