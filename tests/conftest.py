"""Shared fixtures: user folders redirected to a temporary place, so tests never touch ~/.config."""

from __future__ import annotations

import os

import pytest

# Before anything imports Qt: the suite runs headless unless a test starts its own X server.
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


@pytest.fixture(autouse=True)
def user_dirs(tmp_path_factory, monkeypatch):
    """Every test gets empty user config and cache folders of its own."""
    base = tmp_path_factory.mktemp("user")
    monkeypatch.setenv("TELESIM_CONFIG_DIR", str(base / "config"))
    monkeypatch.setenv("TELESIM_CACHE_DIR", str(base / "cache"))
    return base
