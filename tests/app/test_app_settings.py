"""What the app remembers: a settings file from an older version (with its device ports, which
nothing read) loads; a corrupt one is set aside with one message; saving is atomic."""

from __future__ import annotations

import json

import pytest

from telesim_gui.core.app_settings import AppSettings


def test_an_older_file_with_keys_no_longer_used_loads():
    path = AppSettings.path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"last_profile": "baxter", "udp_port": 5005, "serial_port": "/dev/x",
                                "rosbridge_url": "ws://localhost:9090", "view": "front"}))
    settings, problem = AppSettings.load()
    assert problem is None and settings.last_profile == "baxter" and settings.view == "front"
    assert not hasattr(settings, "udp_port")


def test_a_corrupt_file_gives_the_defaults_and_one_message():
    path = AppSettings.path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("{not json")
    settings, problem = AppSettings.load()
    assert settings == AppSettings() and "could not be read" in problem
    assert path.with_suffix(".json.corrupt").exists()


@pytest.mark.parametrize("content", [b"[" * 10_000_000, b"[" * 100_000], ids=["10 MB", "100 kB deep"])
def test_a_huge_or_deeply_nested_file_gives_the_defaults_and_one_message(content):
    path = AppSettings.path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content)
    settings, problem = AppSettings.load()
    assert settings == AppSettings() and "using defaults" in problem and "\n" not in problem
    assert path.with_suffix(".json.corrupt").exists()


def test_save_then_load_round_trips():
    AppSettings(last_profile="ur3_t42", view="birds-eye").save()
    settings, problem = AppSettings.load()
    assert problem is None and settings.last_profile == "ur3_t42" and settings.view == "birds-eye"
