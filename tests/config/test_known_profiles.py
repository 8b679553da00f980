"""An unknown robot name is answered with every reference that would work, variants included:
`robot check nosuchrobot` names `baxter:left` as `telesim-gui robots` lists it, and a user's
own profile with variants is listed the same way."""

from __future__ import annotations

import re

import yaml

from telesim_gui.cli import main
from telesim_gui.core import paths


def _known(err: str) -> list[str]:
    found = re.search(r"\(known: (.*)\)", err)
    assert found, err
    return found.group(1).split(", ")


def _listed(capsys) -> list[str]:
    assert main(["robots"]) == 0
    rows = capsys.readouterr().out.splitlines()[1:]
    return [row.split()[0] for row in rows]


def test_an_unknown_name_lists_every_profile_and_variant(capsys):
    assert main(["robot", "check", "nosuchrobot"]) == 2
    err = capsys.readouterr().err
    assert "nosuchrobot: no robot profile of that name" in err
    known = _known(err)
    assert "baxter:left" in known and "baxter" in known and "ur3_t42" in known
    assert sorted(known) == sorted(_listed(capsys))  # the same names `robots` shows


def test_a_user_profiles_variants_are_listed_too(capsys):
    builtin = paths.BUILTIN_ROBOTS_DIR / "ur3_t42.yaml"
    raw = yaml.safe_load(builtin.read_text(encoding="utf-8"))
    raw["name"] = "my_arm"
    raw["variants"] = {"slow": {"safety": {"speed_scale": 0.25}}}
    paths.user_robots_dir().mkdir(parents=True, exist_ok=True)
    (paths.user_robots_dir() / "my_arm.yaml").write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    assert main(["robot", "check", "no_arm"]) == 2
    known = _known(capsys.readouterr().err)
    assert {"my_arm", "my_arm:slow", "baxter:left"} <= set(known)
