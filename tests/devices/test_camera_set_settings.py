"""The camera specs the app remembers (AppSettings.cameras): kept in order and round-tripped; a
file edited by hand with something else there loads, with that left out, never fatal."""

from __future__ import annotations

import json

import pytest

from telesim_gui.core.app_settings import MAX_REMEMBERED_CAMERAS, AppSettings


def test_the_cameras_round_trip_in_their_order():
    AppSettings(cameras=["camera:file=side.avi", "camera:0"]).save()
    settings, problem = AppSettings.load()
    assert problem is None and settings.cameras == ["camera:file=side.avi", "camera:0"]


@pytest.mark.parametrize("stored, kept", [
    ("camera:0", []),  # a string, not a list
    ({"front": "camera:0"}, []),
    (["camera:0", 7, None, "", "  ", ["camera:1"], " camera:0 ", "camera:2"], ["camera:0", "camera:2"]),
    (["x" * 5000, "camera:1"], ["camera:1"]),
    ([f"camera:{i}" for i in range(100)], [f"camera:{i}" for i in range(MAX_REMEMBERED_CAMERAS)]),
])
def test_a_hand_edited_cameras_entry_loads_with_what_is_not_a_spec_left_out(stored, kept):
    path = AppSettings.path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"last_profile": "baxter", "cameras": stored}))
    settings, problem = AppSettings.load()
    assert problem is None and settings.last_profile == "baxter"
    assert settings.cameras == kept
