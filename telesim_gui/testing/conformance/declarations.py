"""What a driver class declares, checked the way the app reads it: the scheme the registry
matches a spec on, the title the connection panel lists, and the parameters its form and the
command line are built from (core/devices/driver.py)."""

from __future__ import annotations

import re

from telesim_gui.core.devices.driver import Driver, Param

KINDS = (str, int, float, bool)  # what Param.convert and the panel's form know
SCHEME = re.compile(r"[a-z][a-z0-9-]*\Z")  # split_scheme ends a scheme at ':' or '?' and lowers it


def declaration_problems(cls: type[Driver]) -> list[str]:
    """One line per thing wrong in `cls`'s declarations; empty if it is well declared."""
    problems = []
    if not SCHEME.match(cls.SCHEME or ""):
        problems.append(f"SCHEME {cls.SCHEME!r} is not lower-case letters, digits and '-'")
    if not cls.TITLE:
        problems.append("TITLE is empty: the connection panel lists the driver by it")
    names = [p.name for p in cls.PARAMS]
    if len(set(names)) != len(names):
        problems.append(f"PARAMS repeat a name: {names}")
    keys = [p.spec_key for p in cls.PARAMS if p.where == "query"]
    if len(set(keys)) != len(keys):
        problems.append(f"PARAMS repeat a query key: {keys}")
    wheres = [p.where for p in cls.PARAMS if p.where != "query"]
    if len(set(wheres)) != len(wheres):
        problems.append(f"more than one parameter lives in the same part of the spec: {wheres}")
    if "arg" in wheres and {"host", "port", "path"} & set(wheres):
        problems.append("a spec has either an ARG or a //HOST, not both")
    if {"port", "path"} & set(wheres) and "host" not in wheres:
        problems.append("a port or path needs a host parameter (scheme://HOST:PORT/PATH)")
    for param in cls.PARAMS:
        problems += [f"{param.name}: {p}" for p in _param_problems(param)]
    return problems


def _param_problems(param: Param) -> list[str]:
    problems = []
    if not param.name.isidentifier():
        problems.append("the name is the constructor's keyword: it must be an identifier")
    if param.kind not in KINDS:
        problems.append(f"kind {param.kind!r} is not one of str, int, float, bool")
    if param.where == "query" and not param.help:
        problems.append("an option needs its help: the panel's form and --help show it")
    if param.default is not None:
        try:
            if param.convert(param.default) != param.default:
                problems.append(f"the default {param.default!r} is not of its kind")
        except ValueError as exc:
            problems.append(f"the default is refused by its own check ({exc})")
    return problems
