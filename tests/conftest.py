"""Shared fixtures: user folders redirected to a temporary place, so tests never touch ~/.config."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

# Before anything imports Qt: the suite runs headless unless a test starts its own X server.
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


@pytest.fixture(autouse=True)
def user_dirs(tmp_path_factory, monkeypatch):
    """Every test gets empty user config and cache folders of its own."""
    base = tmp_path_factory.mktemp("user")
    monkeypatch.setenv("TELESIM_CONFIG_DIR", str(base / "config"))
    monkeypatch.setenv("TELESIM_CACHE_DIR", str(base / "cache"))
    monkeypatch.setenv("TELESIM_DATA_DIR", str(base / "data"))
    return base


REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ur3_copy(tmp_path) -> Path:
    """The built-in UR3 profile copied to a lab folder of its own, free to edit and save."""
    path = tmp_path / "lab" / "ur3_t42.yaml"
    path.parent.mkdir()
    shutil.copy(REPO / "robots" / "ur3_t42.yaml", path)
    return path


@pytest.fixture
def controller():
    """A running in-process teleoperation session on the UR3, stopped after the test."""
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.teleop.controller import TeleopController

    c = TeleopController(load_profile("ur3_t42", deep=False))
    c.start()
    yield c
    c.stop()
