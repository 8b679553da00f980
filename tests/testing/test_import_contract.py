"""The core never imports the test kit (pyproject.toml, "The core never imports the test kit"),
and the contract is no decoration: in a copy of the package, one lazy import of
telesim_gui.testing inside a core function breaks it."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONTRACT = "The core never imports the test kit"


def lint(root: Path) -> str:
    # lint-imports puts its working directory first on sys.path, so it analyses the copy.
    lint_imports = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run([str(lint_imports), "--no-cache"], cwd=root, capture_output=True, text=True, timeout=120)
    return done.stdout + done.stderr


def test_a_lazy_import_of_the_test_kit_in_the_core_breaks_the_contract(tmp_path):
    shutil.copytree(ROOT / "telesim_gui", tmp_path / "telesim_gui", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    assert f"{CONTRACT} KEPT" in lint(tmp_path)
    registry = tmp_path / "telesim_gui" / "core" / "devices" / "registry.py"
    registry.write_text(registry.read_text() + "\n\ndef _clock():\n"
                        "    from telesim_gui.testing.clock import FakeClock\n\n    return FakeClock\n")
    out = lint(tmp_path)
    assert f"{CONTRACT} BROKEN" in out and "telesim_gui.core.devices.registry -> telesim_gui.testing.clock" in out, out
