"""The pose sources that are parts of a session (the virtual controller, the autopilot) are
declared and found like every other driver, through the entry points and the registry, and are
built from the session's pieces in DriverContext; the connection panel's listing of devices
leaves them out, since it offers them by name."""

from __future__ import annotations

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.devices.virtual_controller import VirtualController
from telesim_gui.core.task.autopilot_source import AutopilotSource

HOME = ((0.3, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0))


@pytest.fixture(autouse=True)
def fresh_registry():
    registry._cache.clear()
    yield
    registry._cache.clear()


@pytest.fixture(scope="module")
def loaded():
    return load_profile("ur3_t42", deep=False)


def test_every_pose_source_is_found_through_the_registry():
    every = {e.scheme: e for e in registry.drivers("source", session_parts=True)}
    assert {"virtual", "script", "udp", "replay", "openvr", "ros", "spacemouse", "autopilot"} <= set(every)
    assert every["virtual"].cls is VirtualController and every["autopilot"].cls is AutopilotSource
    devices = {e.scheme for e in registry.drivers("source")}
    assert "virtual" not in devices and "autopilot" not in devices and {"script", "replay", "udp"} <= devices


def test_virtual_is_the_sessions_own_controller(loaded):
    mine = VirtualController(*HOME)
    assert open_source("virtual", loaded.profile, HOME, virtual=mine) is mine
    with pytest.raises(ValueError, match="'virtual' is not a pose source outside a session"):
        open_source("virtual", loaded.profile, HOME)
    with pytest.raises(ValueError, match="virtual takes no arg"):
        open_source("virtual:other", loaded.profile, HOME, virtual=mine)


def test_the_autopilot_is_built_on_the_sessions_task_and_refuses_a_real_robot(loaded):
    task = object()  # the session's TaskTwin: only handed on here (connect() would use it)
    session = {"loaded": loaded, "task": task, "arm_q": lambda: None, "robot_spec": "ur-rtde://10.0.0.5"}
    with pytest.raises(ValueError, match="'autopilot' is not a pose source outside a session"):
        open_source("autopilot", loaded.profile, HOME)
    with pytest.raises(ValueError, match=r"^the autopilot would drive a real robot \(ur-rtde://10\.0\.0\.5\)"):
        open_source("autopilot", loaded.profile, HOME, robot_simulated=False, **session)
    allowed = open_source("autopilot", loaded.profile, HOME, robot_simulated=False, allow_real_robot=True, **session)
    on_the_twin = open_source("autopilot", loaded.profile, HOME, **session)
    for source in (allowed, on_the_twin):
        assert isinstance(source, AutopilotSource) and source.task is task and source.loaded is loaded


def test_the_error_for_an_unknown_source_lists_the_devices_as_before():
    with pytest.raises(ValueError, match=r"is not a pose source this build has \(known: script, udp, replay"):
        registry.find("source", "tcp://x")


def test_a_stalled_autopilot_resumes_where_it_was_instead_of_leaping_ahead(loaded, monkeypatch):
    # A thread the kernel kept waiting 2 s (a loaded machine): the operator's clock moves on by
    # at most MAX_STEP_S, so its hand does not leap along its path past the 5 cm jump guard.
    from telesim_gui.core.task import autopilot_source

    real = autopilot_source.time.monotonic
    offset = [0.0]
    monkeypatch.setattr(autopilot_source.time, "monotonic", lambda: real() + offset[0])
    seen: list[float] = []
    source = AutopilotSource(loaded, task=None, arm_q=lambda: None)

    class Pilot:
        def update(self, t, tcp, allowed, bound):
            seen.append(t)
            if len(seen) == 5:
                offset[0] += 2.0  # the stall
            if len(seen) == 12:
                source._stop.set()

    class Task:
        def tcp_pose(self):
            return HOME

    source.pilot, source.task = Pilot(), Task()
    source._think()
    steps = [b - a for a, b in zip(seen, seen[1:], strict=False)]
    assert len(seen) == 12 and max(steps) <= autopilot_source.MAX_STEP_S + 1e-9
    assert all(step >= 0 for step in steps)
