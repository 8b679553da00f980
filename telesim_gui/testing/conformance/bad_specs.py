"""Specs a user could mistype, made from a driver's own declarations: an unknown option, and a
value of the wrong kind or outside the choices for each parameter that has a kind or choices.
Each must be refused with a ValueError whose message names what is wrong."""

from __future__ import annotations

from telesim_gui.core.devices.driver import Driver, Param

UNKNOWN_OPTION = "no_such_option"
WRONG = {int: "1.5x", float: "not-a-number", bool: "maybe"}  # what no converter takes


def with_option(spec: str, key: str, value: str) -> str:
    """`spec` with `key=value` in its query; a later value wins, so this one is the one read."""
    return f"{spec}{'&' if '?' in spec else '?'}{key}={value}"


def mistyped_specs(cls: type[Driver], spec: str) -> dict[str, str]:
    """{bad spec: the word its refusal must name} for `cls`, starting from a good `spec`."""
    bad = {with_option(spec, UNKNOWN_OPTION, "1"): UNKNOWN_OPTION}
    for param in cls.PARAMS:
        value = _wrong_value(param)
        if value is None:
            continue
        if param.where == "query":
            bad[with_option(spec, param.spec_key, value)] = param.spec_key
        elif param.where == "arg":
            query = spec.partition("?")[2]
            bad[f"{cls.SCHEME}:{value}" + (f"?{query}" if query else "")] = param.spec_key
    return bad


def _wrong_value(param: Param) -> str | None:
    if param.choices:
        return "no-such-choice"
    return WRONG.get(param.kind)
