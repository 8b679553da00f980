"""A third-party driver package, installed into this venv as a user would install it, is a pose
source like the built-in ones: its entry point is seen, it passes the conformance suite (its own
test file, run by pytest as its author would run it) and the connection panel offers and
connects it. The sample is tests/sample_plugin; it is uninstalled again after these tests."""

from __future__ import annotations

import importlib
import os
import re
import shutil
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

from telesim_gui.core.devices import registry

SAMPLE = Path(__file__).resolve().parents[1] / "sample_plugin"
DISTRIBUTION, MODULE, SCHEME = "telesim-circle-source", "telesim_circle", "circle"


def pip(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pip", *args, "--no-input", "--disable-pip-version-check"],
                          capture_output=True, text=True, timeout=300)


def forget_the_sample() -> None:
    """What this process has cached about installed packages and drivers, dropped."""
    for name in [m for m in sys.modules if m == MODULE or m.startswith(f"{MODULE}.")]:
        del sys.modules[name]
    importlib.invalidate_caches()
    registry._cache.clear()


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The sample, pip-installed (not editable: a user's install) from a copy, so building it
    leaves nothing in the checkout."""
    # --no-build-isolation builds with this venv's setuptools, which must be able to make a
    # wheel (setuptools 70.1 can alone; older ones need the `wheel` package).
    probe = subprocess.run([sys.executable, "-c", "from setuptools.dist import Distribution; "
                            "Distribution().get_command_class('bdist_wheel')"], capture_output=True, text=True)
    assert probe.returncode == 0, (f"this venv ({sys.executable}) cannot build a wheel: pip install "
                                   f"setuptools wheel\n{probe.stderr}")
    source = tmp_path_factory.mktemp("plugin") / "sample_plugin"
    shutil.copytree(SAMPLE, source, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "build"))
    done = pip("install", "--no-deps", "--no-build-isolation", str(source))
    assert done.returncode == 0, done.stdout + done.stderr
    forget_the_sample()
    try:
        yield source
    finally:
        gone = pip("uninstall", "-y", DISTRIBUTION)
        forget_the_sample()
        assert gone.returncode == 0, gone.stdout + gone.stderr


def test_its_entry_point_is_seen(installed):
    # (A new process sees it too: the conformance run below starts with that check.)
    declared = {ep.name: ep.value for ep in entry_points(group=registry.GROUPS["source"])}
    assert declared.get(SCHEME) == "telesim_circle.source:CircleSource"
    entry = registry.find("source", SCHEME)
    assert entry.cls is not None and entry.cls.__module__ == "telesim_circle.source" and entry.unavailable is None


def test_it_passes_the_conformance_suite_run_by_its_own_pytest(installed):
    from telesim_gui.testing.conformance import PoseSourceConformance

    # Every inherited check but the one it has nothing for (no device to be unreachable), and
    # its own: each must be reported passed, so a suite that collected nothing cannot pass here.
    skipped = {"test_a_failed_connect_says_why_and_closes"}
    wanted = {name for name in dir(PoseSourceConformance) if name.startswith("test_")} - skipped
    wanted.add("test_the_hand_stays_on_its_circle")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rA"],
                         cwd=installed, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    passed = set(re.findall(r"^PASSED tests/test_circle_conformance.py::TestCircleSource::(\w+)", out, re.MULTILINE))
    assert passed == wanted, out


def test_the_connection_panel_offers_and_connects_it(installed, qtbot, controller):
    from telesim_gui.ui.panels import ConnectionPanel

    panel = ConnectionPanel(controller)
    qtbot.addWidget(panel)
    panel.show()
    index = panel.kind.findData(SCHEME)
    assert index >= 0, [panel.kind.itemText(i) for i in range(panel.kind.count())]
    assert panel.kind.itemText(index) == "Circle (sample plug-in)"  # not "(unavailable)"
    panel.kind.setCurrentIndex(index)
    panel.connect_button.click()
    qtbot.waitUntil(lambda: type(controller.source).__name__ == "CircleSource", timeout=10_000)
    assert controller.source.status().state == "connected" and panel.message.text() == ""
    qtbot.waitUntil(lambda: controller.source.latest() is not None, timeout=10_000)
    panel.stop()
