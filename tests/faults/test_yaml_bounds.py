"""Files too big or too deep for their kind are refused, in one line naming the limit, before
PyYAML builds anything: the 10 MB of `[` that was a RecursionError (exit 1), the megabytes of
base64 that took twenty seconds to refuse, the alias bomb that validation would walk forever.

No test here asserts a time (the machine may be loaded): a file refused by its size or shape is
refused without being parsed, which the messages show — they name the limit that was crossed.
"""

from __future__ import annotations

import base64
import os
import subprocess
import sys
from pathlib import Path

import pytest

from telesim_gui.cli import main
from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import list_profiles, load_profile
from telesim_gui.core.config.yaml_io import read_yaml
from telesim_gui.core.config.yaml_limits import PROFILE_LIMITS, YamlLimits, YamlOverLimit

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "telesim_gui"
MB = 1_000_000


def laughs(levels: int = 9) -> str:
    """'Billion laughs': each anchor a list of nine aliases of the one before; about 400 bytes
    that stand for 9**levels values once expanded."""
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def nested_mapping(depth: int) -> str:
    """A block mapping `depth` levels deep, as a person might indent one."""
    return "".join("  " * level + f"k{level}:\n" for level in range(depth)) + "  " * depth + "leaf: 1\n"


def test_ten_megabytes_of_brackets_is_one_line_naming_the_limit_and_exit_2(tmp_path):
    """The finding: `robot check` of this file was `internal error: RecursionError`, status 1."""
    path = tmp_path / "brackets.yaml"
    path.write_bytes(b"[" * (10 * MB))
    done = subprocess.run([sys.executable, "-m", "telesim_gui", "robot", "check", str(path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert lines == ["brackets.yaml: 10 MB is over the 1 MB a robot profile may be"], done.stderr
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr


def test_megabytes_of_base64_are_refused_by_their_size_not_parsed(tmp_path, capsys):
    """The finding: 10 MB of base64 took 20.6 s to be refused ('must be a YAML mapping')."""
    path = tmp_path / "blob.yaml"
    path.write_text(base64.b64encode(os.urandom(7_500_000)).decode("ascii"), encoding="ascii")
    assert path.stat().st_size == 10 * MB
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].endswith("blob.yaml: 10 MB is over the 1 MB a robot profile may be"), err


def test_a_size_just_over_the_limit_is_said_in_bytes_not_as_the_limit_itself(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"# padding\n" * 102_889)  # 1,028,890 bytes: "1.0 MB is over the 1 MB" would puzzle
    with pytest.raises(YamlOverLimit, match=r"^1,028,890 bytes is over the 1 MB a robot profile may be$"):
        read_yaml(path, PROFILE_LIMITS)


def test_a_stream_without_a_size_is_read_no_further_than_the_limit():
    with pytest.raises(YamlOverLimit, match=r"^is longer than the 1 MB a robot profile may be$"):
        read_yaml(Path("/dev/zero"), PROFILE_LIMITS)


@pytest.mark.parametrize("text, line", [
    pytest.param("[" * 200_000, 1, id="200-kB-of-flow-brackets"),  # libyaml's own 1,000-level stop
    pytest.param("x: " + "[" * 40 + "]" * 40 + "\n", 1, id="40-flow-levels"),
    pytest.param(nested_mapping(40), 33, id="40-block-levels"),
])
def test_nesting_past_the_limit_under_the_size_limit_is_one_line_naming_it(tmp_path, capsys, text, line):
    """Old code: a RecursionError from the recursive composer for the first (status 1), and a
    profile problem that named no limit for the others."""
    path = tmp_path / "deep.yaml"
    path.write_text(text, encoding="utf-8")
    assert path.stat().st_size < PROFILE_LIMITS.max_bytes
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{path}: line {line}: nests deeper than the 32 levels a robot profile may have"], err


def test_nesting_at_the_limit_still_reads(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text(nested_mapping(31), encoding="utf-8")  # 31 mappings, the leaf's the 32nd
    data = read_yaml(path, PROFILE_LIMITS)
    for level in range(31):
        data = data[f"k{level}"]
    assert data == {"leaf": 1}


def test_an_alias_bomb_is_refused_by_the_values_it_expands_to(tmp_path):
    """400 bytes, 9**9 values: validation's error message would repr all of them, and hang."""
    path = tmp_path / "laughs.yaml"
    path.write_text((REPO / "robots" / "ur3_t42.yaml").read_text(encoding="utf-8").replace(
        "description:", laughs() + "description: *a9\nold_description:", 1), encoding="utf-8")
    with pytest.raises(ProfileInvalid) as caught:
        load_profile(path, deep=False)
    (problem,) = caught.value.problems
    assert problem.message == ("holds more than the 20,000 values a robot profile may have "
                               "(aliases count as what they repeat)")


def test_aliases_nest_as_deep_as_what_they_repeat(tmp_path):
    limits = YamlLimits("a test file", max_bytes=MB, max_depth=5, max_values=1_000)
    path = tmp_path / "aliases.yaml"
    path.write_text("a: &a [[[1]]]\nb: [[*a]]\n", encoding="utf-8")  # b: 2 levels + a's 3, under the root
    with pytest.raises(YamlOverLimit, match="nests deeper than the 5 levels a test file may have"):
        read_yaml(path, limits)
    path.write_text("a: &a [[[1]]]\nb: [*a]\n", encoding="utf-8")
    assert read_yaml(path, limits) == {"a": [[[1]]], "b": [[[[1]]]]}


def test_the_shipped_files_are_far_inside_their_limits():
    """The limits leave room: the largest shipped profile uses a fraction of each."""
    for path in [*(REPO / "robots").glob("*.yaml"), *(REPO / "resources" / "protocols").glob("*.yaml")]:
        assert path.stat().st_size * 100 < PROFILE_LIMITS.max_bytes, path
        tight = YamlLimits("a shipped file", max_bytes=MB, max_depth=8, max_values=1_000)
        read_yaml(path, tight)  # raises past 8 levels or 1,000 values


def test_a_listing_of_profiles_survives_an_oversized_one_and_points_at_robot_check(tmp_path, capsys, user_dirs):
    folder = user_dirs / "config" / "robots"
    folder.mkdir(parents=True)
    (folder / "huge.yaml").write_bytes(b"[" * (2 * MB))
    assert "huge" in [entry.name for entry in list_profiles()]
    assert main(["robots"]) == 0
    (row,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("huge ")]
    assert "invalid: 1 problem(s), see `telesim-gui robot check huge`" in row


def test_every_yaml_reader_goes_through_the_bounded_one():
    """Parsing a file's text is yaml_io's alone (read_yaml takes its limits as a required
    argument); elsewhere in the package PyYAML may only dump."""
    allowed = {PACKAGE / "core" / "config" / "yaml_io.py", PACKAGE / "core" / "config" / "yaml_limits.py"}
    readers = ("yaml.load(", "yaml.safe_load(", "yaml.compose(", "yaml.full_load(", "yaml.unsafe_load(",
               "yaml.load_all(", "yaml.safe_load_all(", "yaml.parse(", "yaml.scan(")
    found = [f"{path.relative_to(REPO)}: {reader}" for path in PACKAGE.rglob("*.py") if path not in allowed
             for reader in readers if reader in path.read_text(encoding="utf-8")]
    assert found == []
