"""The window on a real X server (Xvfb) outlives its pipeline's process and its renderer's
process, each killed with SIGKILL: the E-stop latches, the window says what happened, a restart
comes back latched, the picture greys out and a new renderer draws it again — no traceback."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.ui.test_real_window import xvfb  # noqa: F401 - the fixture: a real X server

pytestmark = pytest.mark.xvfb
DRIVER = Path(__file__).with_name("window_kill_driver.py")


@pytest.mark.parametrize("xvfb", [(1366, 768)], indirect=True, ids=["1366x768"])  # a laptop's screen
def test_the_window_outlives_its_pipeline_and_its_renderer_killed(xvfb):  # noqa: F811
    display, _ = xvfb
    env = dict(os.environ, DISPLAY=display, QT_QPA_PLATFORM="xcb",
               PYTHONPATH=os.pathsep.join([str(DRIVER.parents[2]), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, str(DRIVER)], env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    seen = json.loads(result.stdout.strip().splitlines()[-1])
    assert seen["platform"] == "xcb" and seen["ready"], seen
    assert seen["pipeline_dead_said"] and seen["banner"].startswith("The pipeline's process stopped"), seen
    assert seen["latched_after_kill"] and seen["estop_button"] == "E-STOP LATCHED", seen
    assert seen["pipeline_restarted"] and seen["latched_after_restart"], seen
    assert seen["renderer_dead_greyed"] and seen["renderer_restarted"], seen
    assert seen["window_visible"], seen
