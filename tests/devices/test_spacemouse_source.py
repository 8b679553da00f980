"""SpaceMouse as a velocity pose source: the integrator's arithmetic, then the driver against
telesim_gui/testing/fake_pyspacemouse.py, a stand-in for pyspacemouse (no device here). Every wait is
bounded."""

from __future__ import annotations

import importlib.util
import itertools
import math
import time

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.core.devices.registry import open_driver
from telesim_gui.core.devices.spacemouse.spacemouse_source import (
    MAX_STEP_S,
    SpaceMouseIntegrator,
    SpaceMouseSource,
    dead_banded,
)
from telesim_gui.core.twin.transforms import angle_between, quat_from_rpy, quat_multiply
from telesim_gui.testing.fake_pyspacemouse import (
    ButtonState,
    FakeSpaceMouse,
    SpaceNavigator,
    install,
)

HOME_P = np.array([0.3, -0.1, 0.4])
HOME_Q = quat_from_rpy([math.pi, 0.0, 0.5])  # tool pointing down, as a UR's TCP at home


def reading(buttons=(1, 0), **axes) -> SpaceNavigator:
    values = dict.fromkeys(("x", "y", "z", "roll", "pitch", "yaw"), 0.0) | axes
    return SpaceNavigator(t=0.0, buttons=ButtonState(buttons), **values)


def integrator(**kw) -> SpaceMouseIntegrator:
    settings = {"dead_band": 0.1, "max_linear_speed": 0.2, "max_angular_speed": 0.5} | kw
    return SpaceMouseIntegrator(HOME_P, HOME_Q, **settings)


def run(integ, state, seconds: float, dt: float = 0.01) -> None:
    for _ in range(round(seconds / dt)):
        integ.step(state, dt)


@pytest.mark.parametrize("axis, sign, index", [("x", 1, 0), ("y", -1, 1), ("z", 1, 2)])
def test_full_deflection_moves_at_the_max_speed_along_its_axis(axis, sign, index):
    integ = integrator()
    run(integ, reading(**{axis: sign * 1.0}), 0.5)
    expected = HOME_P.copy()
    expected[index] += sign * 0.2 * 0.5
    np.testing.assert_allclose(integ.position, expected, atol=1e-12)
    assert angle_between(integ.orientation, HOME_Q) < 1e-12


@pytest.mark.parametrize("axis, about", [("pitch", (1, 0, 0)), ("roll", (0, 1, 0)), ("yaw", (0, 0, 1))])
def test_twist_turns_at_the_max_rate_about_its_base_axis(axis, about):
    integ = integrator()
    run(integ, reading(**{axis: 1.0}), 1.0)
    half = 0.5 * 1.0 / 2
    expected = quat_multiply(np.array([*(np.array(about) * math.sin(half)), math.cos(half)]), HOME_Q)
    assert angle_between(integ.orientation, expected) < 1e-9
    np.testing.assert_allclose(integ.position, HOME_P, atol=1e-12)
    assert np.linalg.norm(integ.orientation) == pytest.approx(1.0)


def test_the_dead_band_ignores_small_deflections_and_has_no_step_at_its_edge():
    integ = integrator(dead_band=0.1)
    run(integ, reading(x=0.09, y=-0.1, yaw=0.05), 1.0)
    np.testing.assert_allclose(integ.position, HOME_P, atol=0)
    assert angle_between(integ.orientation, HOME_Q) == 0.0
    assert dead_banded(0.1001, 0.1) == pytest.approx(0.0, abs=1e-3)
    assert dead_banded(0.55, 0.1) == pytest.approx(0.5)
    assert dead_banded(-1.4, 0.1) == -1.0  # a hard push past full scale is full speed, no more


def test_without_the_clutch_the_pose_does_not_move_and_resumes_where_it_was_let_go():
    integ = integrator()
    run(integ, reading(buttons=(0, 0), x=1.0, yaw=1.0), 0.5)
    np.testing.assert_allclose(integ.position, HOME_P, atol=0)
    assert not integ.engaged
    run(integ, reading(buttons=(1, 0), x=1.0), 0.1)
    assert integ.engaged
    held = integ.position.copy()
    run(integ, reading(buttons=(0, 0), x=1.0), 0.3)
    np.testing.assert_array_equal(integ.position, held)
    run(integ, reading(buttons=(1, 0), x=1.0), 0.1)
    np.testing.assert_allclose(integ.position, held + [0.02, 0, 0], atol=1e-12)


def test_button_1_toggles_the_gripper_once_per_press():
    integ = integrator()
    grips = []
    for buttons in [(0, 0), (0, 1), (0, 1), (0, 0), (0, 1), (0, 0)]:
        integ.step(reading(buttons=buttons), 0.01)
        grips.append(integ.grip)
    assert grips == [0.0, 1.0, 1.0, 1.0, 0.0, 0.0]


def test_a_stalled_poll_integrates_at_most_one_bounded_step():
    integ = integrator()
    integ.step(reading(x=1.0), 2.0)
    assert integ.position[0] - HOME_P[0] == pytest.approx(0.2 * MAX_STEP_S)


# --- the driver, with the stand-in device ---

@pytest.fixture
def mouse(monkeypatch):
    device = FakeSpaceMouse()
    install(monkeypatch, device)
    return device


@pytest.fixture
def opened(mouse):
    sources = []

    def open_source(**kw):
        source = SpaceMouseSource(HOME_P, HOME_Q, **kw)
        source.connect()
        sources.append(source)
        return source

    yield open_source
    for source in sources:
        source.close()


def wait_for(source, condition, timeout: float = 5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        sample = source.latest()
        if sample is not None and condition(sample):
            return sample
        time.sleep(0.002)
    raise AssertionError(f"no such sample; latest {source.latest()}, status {source.status()}")


def test_it_starts_at_home_in_the_robot_frame(opened):
    sample = wait_for(opened(), lambda s: True)
    np.testing.assert_allclose(sample.position, HOME_P)
    np.testing.assert_allclose(sample.orientation, HOME_Q)
    assert (sample.frame, sample.valid, sample.engage, sample.grip) == ("robot", True, False, 0.0)


def test_the_device_drives_the_pose_at_the_set_speed(mouse, opened):
    ticks = itertools.count()
    clock = lambda: next(ticks) * 0.01  # noqa: E731 - every poll is exactly 10 ms later
    mouse.set(y=1.0)
    mouse.press(0)
    source = opened(max_linear_speed=0.3, clock=clock)
    sample = wait_for(source, lambda s: s.t >= 0.2)
    # Held since the first poll (t = 0.01): 0.3 m/s × t along +y only.
    np.testing.assert_allclose(sample.position, HOME_P + [0.0, 0.3 * sample.t, 0.0], atol=1e-9)
    assert sample.engage


def test_the_gripper_button_reaches_the_samples(mouse, opened):
    source = opened()
    wait_for(source, lambda s: s.grip == 0.0)
    mouse.press(1)
    wait_for(source, lambda s: s.grip == 1.0)


def test_no_device_is_a_clear_error(mouse):
    mouse.plugged_in = False
    source = SpaceMouseSource(HOME_P, HOME_Q)
    with pytest.raises(RuntimeError, match="no SpaceMouse found"):
        source.connect()
    assert source.status().state == "error"
    assert "no SpaceMouse found" in source.status().last_error


def test_open_raising_is_a_clear_error(mouse):
    mouse.open_raises = True
    source = SpaceMouseSource(HOME_P, HOME_Q)
    with pytest.raises(RuntimeError):
        source.connect()
    assert "No device connected/supported!" in source.status().last_error


def test_unplugging_it_shows_in_the_status(mouse, opened):
    source = opened()
    wait_for(source, lambda s: True)
    mouse.unplug_raises = OSError("read error")
    deadline = time.monotonic() + 5
    while source.status().state != "error" and time.monotonic() < deadline:
        time.sleep(0.005)
    assert "stopped answering" in source.status().last_error
    assert source.latest() is None


def test_a_non_finite_reading_is_dropped_and_counted(mouse, opened):
    mouse.set(x=float("nan"))
    source = opened()
    deadline = time.monotonic() + 5
    while source.status().dropped.get("non_finite", 0) < 2 and time.monotonic() < deadline:
        time.sleep(0.005)
    assert source.status().dropped["non_finite"] >= 2
    assert source.latest() is None


def test_close_closes_the_device(mouse, opened):
    source = opened()
    wait_for(source, lambda s: True)
    source.close()
    assert mouse.calls[-1] == "close" and not mouse.is_open
    assert source.status().state == "disconnected"


def test_open_driver_starts_from_the_profiles_home_tcp(mouse, monkeypatch):
    monkeypatch.setattr(registry, "_cache", {})  # listed afresh, now that the stand-in is installed
    profile = load_profile("ur3_t42", deep=False).profile
    source = open_driver("source", "spacemouse:?max_linear_speed=0.05&dead_band=0.2",
                         DriverContext(profile, (HOME_P, HOME_Q)))
    assert isinstance(source, SpaceMouseSource)
    assert source.parameters() == {"dead_band": 0.2, "max_linear_speed": 0.05, "max_angular_speed": 0.8}
    np.testing.assert_array_equal(source.home[0], HOME_P)


def test_unavailable_names_pyspacemouse_without_the_stand_in():
    if importlib.util.find_spec("pyspacemouse") is not None:
        pytest.skip("pyspacemouse is installed here")
    reason = SpaceMouseSource.unavailable()
    assert "pyspacemouse" in reason and "pip install 'telesim-gui[spacemouse]'" in reason
