"""From a YAML file to a validated RobotProfile, or a list of Problems: never a traceback."""

from __future__ import annotations

import copy
import difflib
import typing
from pathlib import Path

from pydantic import BaseModel, ValidationError

from telesim_gui.core.config.problems import Problem, ProfileInvalid, display_path
from telesim_gui.core.config.profile import RobotProfile
from telesim_gui.core.config.yaml_io import YamlSyntaxError, read_yaml
from telesim_gui.core.config.yaml_limits import PROFILE_LIMITS


def deep_merge(base: dict, overlay: dict) -> dict:
    """A variant's overlay: mappings merge key by key, anything else (lists too) replaces."""
    merged = copy.deepcopy(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _sub_model(model: type[BaseModel] | None, key) -> type[BaseModel] | None:
    """The model class found at one more step of an error location, for 'did you mean' hints."""
    if model is None or not isinstance(key, str) or key not in model.model_fields:
        return None
    annotation = model.model_fields[key].annotation
    stack = [annotation]
    while stack:
        tp = stack.pop()
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            return tp
        stack.extend(typing.get_args(tp))
    return None


def field_path(loc: tuple, raw, root: type[BaseModel] = RobotProfile) -> tuple[str, type[BaseModel] | None]:
    """('arm', 'joints', 2, 'lower') → 'arm.joints[2] (elbow_joint).lower', and the parent model.
    A list item is named by its `name` (or `id`) so a person finds it without counting."""
    text, node, model = "", raw, root
    parent_model = None
    for key in loc:
        parent_model = model
        if isinstance(key, int):
            text += f"[{key}]"
            node = node[key] if isinstance(node, list) and key < len(node) else None
            label = node.get("name", node.get("id")) if isinstance(node, dict) else None
            if isinstance(label, str):
                text += f" ({label})"
        else:
            text += f".{key}" if text else str(key)
            node = node.get(key) if isinstance(node, dict) else None
            model = _sub_model(model, key) if model is not None else None
    return text, parent_model


def _message(err: dict, parent_model: type[BaseModel] | None, loc: tuple) -> str:
    kind = err["type"]
    if kind == "extra_forbidden":
        known = list(parent_model.model_fields) if parent_model else []
        close = difflib.get_close_matches(str(loc[-1]), known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else (f" (known keys: {', '.join(known)})" if known else "")
        return f"unknown key{hint}"
    if kind == "missing":
        return "is required but missing"
    msg = err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
    if kind not in ("value_error", "assertion_error") and "input" in err:
        shown = repr(err["input"])
        msg += f" (got {shown if len(shown) < 60 else shown[:57] + '...'})"
    return msg


def problems_from_validation(exc: ValidationError, raw, file: str,
                             root: type[BaseModel] = RobotProfile) -> list[Problem]:
    """One Problem per validation error of `raw` (loaded into `root`), in file order."""
    problems = []
    for err in exc.errors():
        loc = _clean(err["loc"])
        field, parent_model = field_path(loc, raw, root)
        problems.append(Problem(file, field, _message(err, parent_model, loc)))
    return problems


def _clean(loc) -> tuple:
    # pydantic reports tuple members by position; drop its internal union tags.
    return tuple(k for k in loc if not (isinstance(k, str) and k.startswith("function-")))


def _drop(raw, loc: tuple) -> None:
    node = raw
    for key in loc[:-1]:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return  # already gone with an outer part
    if isinstance(node, dict):
        node.pop(loc[-1], None)


def _set_aside(loc: tuple, root: type[BaseModel]) -> tuple | None:
    """The location of the outermost part with a default on the way to `loc`, or None: leaving it
    out gives the default, which validates, while a required part has nothing to fall back on."""
    model: type[BaseModel] | None = root
    for depth, key in enumerate(loc):
        if isinstance(key, int):
            continue  # a list item: the model stays the item's
        if model is None or key not in model.model_fields:
            return None
        if not model.model_fields[key].is_required():
            return loc[:depth + 1]
        model = _sub_model(model, key)
    return None


def readable_part(raw: dict, exc: ValidationError, root: type[BaseModel] = RobotProfile) -> BaseModel | None:
    """`raw` validated once the faults `exc` found are set aside — unknown keys dropped, a faulty
    part that has a default left to it — so the checks after structure (names against the URDF,
    robots a protocol names) still run and report in the same pass. Never loaded for use; None
    where a required part is wrong, since later checks would then be guessing."""
    salvaged = copy.deepcopy(raw)
    for err in exc.errors():
        loc = _clean(err["loc"])
        aside = loc if err["type"] == "extra_forbidden" else _set_aside(loc, root)
        if not aside:
            return None
        _drop(salvaged, aside)
    try:
        return root.model_validate(salvaged)
    except ValidationError:
        return None


def parse_profile(path: Path, variant: str | None = None) -> RobotProfile:
    """Read and validate one profile file (structure only). Raises ProfileInvalid."""
    file = display_path(path)
    if not Path(path).is_file():
        raise ProfileInvalid([Problem(file, "", "file not found")])
    try:
        raw = read_yaml(path, PROFILE_LIMITS)
    except YamlSyntaxError as exc:
        where = f"line {exc.line}" if exc.line else ""
        raise ProfileInvalid([Problem(file, where, str(exc))]) from None
    except OSError as exc:
        raise ProfileInvalid([Problem(file, "", f"cannot be read ({exc.strerror})")]) from None
    if not isinstance(raw, dict):
        raise ProfileInvalid([Problem(file, "", "must be a YAML mapping of profile sections")])
    if variant is not None:
        variants = raw.get("variants") or {}
        if not isinstance(variants, dict) or variant not in variants:
            known = ", ".join(variants) if isinstance(variants, dict) and variants else "none"
            raise ProfileInvalid([Problem(file, "variants", f"no variant '{variant}' (known: {known})")])
        overlay = variants[variant]
        if not isinstance(overlay, dict):
            raise ProfileInvalid([Problem(file, f"variants.{variant}", "must be a mapping")])
        raw = deep_merge(raw, overlay)
        file = f"{file} [variant {variant}]"
    try:
        return RobotProfile.model_validate(raw)
    except ValidationError as exc:
        raise ProfileInvalid(problems_from_validation(exc, raw, file), readable_part(raw, exc)) from None
