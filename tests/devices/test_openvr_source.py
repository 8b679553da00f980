"""SteamVR controllers and trackers through OpenVR, against telesim_gui/testing/fake_openvr.py, a
stand-in for pyopenvr (no SteamVR can run here). Every wait is bounded."""

from __future__ import annotations

import importlib.util
import math
import time

import numpy as np
import pytest

from telesim_gui.core.devices.openvr.openvr_source import OpenVRSource, pose_from_matrix
from telesim_gui.core.twin.transforms import quat_to_matrix
from telesim_gui.testing import fake_openvr as vr
from telesim_gui.testing.fake_openvr import FakeDevice, FakeSteamVR, install

HMD, INDEX_A, INDEX_B = 0, 3, 4


def wait_until(condition, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.002)
    return condition()


def matrix(rotation, position) -> np.ndarray:
    return np.hstack([np.asarray(rotation, dtype=float), np.reshape(position, (3, 1))])


@pytest.fixture
def room(monkeypatch):
    steamvr = FakeSteamVR()
    steamvr.devices[HMD] = FakeDevice("LHR-HMD00000", vr.TrackedDeviceClass_HMD, display_hz=144.0)
    steamvr.devices[1] = FakeDevice("LHB-BASE0001", vr.TrackedDeviceClass_TrackingReference)
    steamvr.devices[INDEX_A] = FakeDevice("LHR-AAAA0001", matrix=matrix(np.eye(3), [0.1, 1.0, -0.2]))
    steamvr.devices[INDEX_B] = FakeDevice("LHR-BBBB0002", matrix=matrix(np.eye(3), [0.5, 1.1, -0.4]))
    install(monkeypatch, steamvr)
    return steamvr


@pytest.fixture
def opened(room):
    sources = []

    def open_source(spec="openvr"):
        source = OpenVRSource(**OpenVRSource.parse_spec(spec))
        source.connect()
        sources.append(source)
        return source

    yield open_source
    for source in sources:
        source.close()


def sample_where(source, condition):
    assert wait_until(lambda: source.latest() is not None and condition(source.latest())), source.latest()
    return source.latest()


def test_a_known_rotation_becomes_its_quaternion_field_by_field():
    # 90° about y (SteamVR's up axis): x → -z, z → x.
    rotation = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
    position, q = pose_from_matrix(matrix(rotation, [0.25, 1.5, -0.75]))
    assert position.tolist() == [0.25, 1.5, -0.75]
    s = math.sqrt(0.5)
    np.testing.assert_allclose(q, [0.0, s, 0.0, s], atol=1e-12)  # x, y, z, w
    assert np.linalg.norm(q) == pytest.approx(1.0)


def test_any_rotation_round_trips_through_the_float32_matrix(room, opened):
    q_true = np.array([0.3, -0.5, 0.2, 0.787])
    q_true /= np.linalg.norm(q_true)
    room.devices[INDEX_A].matrix = matrix(quat_to_matrix(q_true), [1.0, 2.0, 3.0])
    source = opened("openvr:LHR-AAAA0001")
    sample = sample_where(source, lambda s: s.valid)
    assert sample.frame == "steamvr"
    np.testing.assert_allclose(sample.position, [1.0, 2.0, 3.0], atol=1e-6)
    assert min(np.linalg.norm(sample.orientation - q_true), np.linalg.norm(sample.orientation + q_true)) < 1e-6
    assert np.linalg.norm(sample.orientation) == pytest.approx(1.0, abs=1e-12)


def test_it_polls_the_standing_universe_for_every_device_at_the_headsets_rate(room, opened):
    source = opened()
    assert wait_until(lambda: room.count("getDeviceToAbsoluteTrackingPose") >= 3)
    call = next(c for c in room.calls if c[0] == "getDeviceToAbsoluteTrackingPose")
    assert call[1:] == (vr.TrackingUniverseStanding, 0, vr.k_unMaxTrackedDeviceCount)
    assert ("init", vr.VRApplication_Background) in room.calls
    assert source.poll_hz == 144.0


def test_without_a_headset_it_polls_at_90_hz(room, opened):
    del room.devices[HMD]
    assert opened().poll_hz == 90.0


def test_the_first_controller_is_chosen_when_no_serial_is_given(room, opened):
    source = opened()
    sample = sample_where(source, lambda s: s.valid)
    np.testing.assert_allclose(sample.position, [0.1, 1.0, -0.2], atol=1e-6)  # A, index 3


def test_the_serial_chooses_the_device_even_when_indices_swap(room, opened):
    source = opened("openvr:LHR-BBBB0002")
    sample_where(source, lambda s: s.valid and np.allclose(s.position, [0.5, 1.1, -0.4], atol=1e-6))
    # SteamVR restarted: the two controllers came back in the other order.
    with room.lock:
        room.devices[INDEX_A], room.devices[INDEX_B] = room.devices[INDEX_B], room.devices[INDEX_A]
    # Index 4 now holds A: never publish A's pose as B's, not even for one poll.
    deadline = time.monotonic() + 0.1
    while time.monotonic() < deadline:
        sample = source.latest()
        assert not (sample.valid and np.allclose(sample.position, [0.1, 1.0, -0.2], atol=1e-6))
        time.sleep(0.001)
    sample = sample_where(source, lambda s: s.valid)
    np.testing.assert_allclose(sample.position, [0.5, 1.1, -0.4], atol=1e-6)
    room.devices[INDEX_A].matrix = matrix(np.eye(3), [0.5, 1.2, -0.4])  # B (now at index 3) moves
    sample_where(source, lambda s: s.valid and np.allclose(s.position, [0.5, 1.2, -0.4], atol=1e-6))


def test_a_device_that_reconnects_elsewhere_is_found_again(room, opened, monkeypatch):
    from telesim_gui.core.devices.openvr import openvr_source
    monkeypatch.setattr(openvr_source, "RESOLVE_EVERY_S", 0.01)
    source = opened("openvr:LHR-BBBB0002")
    sample_where(source, lambda s: s.valid)
    room.devices[INDEX_B].connected = False
    sample_where(source, lambda s: not s.valid)
    with room.lock:
        room.devices[7] = FakeDevice("LHR-BBBB0002", matrix=matrix(np.eye(3), [0.0, 0.9, 0.0]))
        del room.devices[INDEX_B]
    sample = sample_where(source, lambda s: s.valid)
    np.testing.assert_allclose(sample.position, [0.0, 0.9, 0.0], atol=1e-6)


def test_the_trigger_is_the_grip_from_whichever_axis_is_the_trigger(room, opened):
    room.devices[INDEX_A].axis_types = (vr.k_eControllerAxis_Joystick, 0, vr.k_eControllerAxis_Trigger, 0, 0)
    room.devices[INDEX_A].trigger = 0.7
    source = opened("openvr:LHR-AAAA0001")
    assert sample_where(source, lambda s: s.valid).grip == pytest.approx(0.7, abs=1e-6)
    room.devices[INDEX_A].trigger = 0.0
    sample_where(source, lambda s: s.grip == 0.0)


def test_hold_engages_while_the_button_is_down(room, opened):
    source = opened("openvr:LHR-AAAA0001?engage=grip&engage_mode=hold")
    sample_where(source, lambda s: s.valid and not s.engage)
    room.press(INDEX_A, vr.k_EButton_Grip)
    sample_where(source, lambda s: s.engage)
    room.press(INDEX_A, vr.k_EButton_Grip, down=False)
    sample_where(source, lambda s: not s.engage)


def test_toggle_switches_on_each_press_of_the_chosen_button(room, opened):
    source = opened("openvr:LHR-AAAA0001?engage=a")
    assert source.engage_mode == "toggle"
    sample_where(source, lambda s: s.valid and not s.engage)
    room.press(INDEX_A, vr.k_EButton_Grip)  # not the chosen button
    time.sleep(0.03)
    assert not source.latest().engage
    room.press(INDEX_A, vr.k_EButton_A)
    sample_where(source, lambda s: s.engage)
    room.press(INDEX_A, vr.k_EButton_A, down=False)
    time.sleep(0.03)
    assert source.latest().engage  # released: still on
    room.press(INDEX_A, vr.k_EButton_A)
    sample_where(source, lambda s: not s.engage)


@pytest.mark.parametrize("lose", [
    lambda d: setattr(d, "valid", False),
    lambda d: setattr(d, "result", vr.TrackingResult_Running_OutOfRange),
    lambda d: setattr(d, "connected", False),
])
def test_tracking_loss_gives_invalid_samples_and_lets_go_of_the_toggle(room, opened, lose):
    source = opened("openvr:LHR-AAAA0001")
    sample_where(source, lambda s: s.valid)
    room.press(INDEX_A, vr.k_EButton_Grip)
    good = sample_where(source, lambda s: s.engage)
    lose(room.devices[INDEX_A])
    lost = sample_where(source, lambda s: not s.valid)
    assert not lost.engage
    np.testing.assert_array_equal(lost.position, good.position)  # held at the last good pose
    assert source.status().state == "connected"
    device = room.devices[INDEX_A]
    device.valid, device.result, device.connected = True, vr.TrackingResult_Running_OK, True
    back = sample_where(source, lambda s: s.valid)
    time.sleep(0.03)
    assert not back.engage and not source.latest().engage  # the grip is still held: not a press
    room.press(INDEX_A, vr.k_EButton_Grip, down=False)
    time.sleep(0.03)
    room.press(INDEX_A, vr.k_EButton_Grip)
    sample_where(source, lambda s: s.engage)


def test_a_non_finite_matrix_is_dropped_and_counted(room, opened):
    bad = matrix(np.eye(3), [0.0, 1.0, 0.0])
    bad[0, 3] = np.nan
    room.devices[INDEX_A].matrix = bad
    source = opened("openvr:LHR-AAAA0001")
    assert wait_until(lambda: source.status().dropped.get("non_finite", 0) >= 2)
    assert source.latest() is None


def test_steamvr_not_running_is_a_clear_error(room):
    room.init_error = vr.error_code.InitError_Init_NoServerForBackgroundApp(110, "")
    source = OpenVRSource()
    with pytest.raises(RuntimeError, match="SteamVR is not running"):
        source.connect()
    assert source.status().state == "error"
    assert source.status().last_error.startswith("SteamVR is not running")
    source.close()
    assert ("shutdown",) not in room.calls


def test_another_init_error_is_named(room):
    room.init_error = vr.error_code.InitError_Init_HmdNotFound(108, "")
    source = OpenVRSource()
    with pytest.raises(RuntimeError):
        source.connect()
    assert "Init_HmdNotFound" in source.status().last_error


def test_close_shuts_openvr_down(room, opened):
    source = opened()
    sample_where(source, lambda s: s.valid)
    source.close()
    assert room.calls[-1] == ("shutdown",) and not room.running
    assert source.status().state == "disconnected" and source.latest() is None


def test_no_controller_is_reported_not_raised(room, opened):
    for index in (INDEX_A, INDEX_B):
        del room.devices[index]
    source = opened()
    assert wait_until(lambda: source.status().last_error is not None)
    assert "no controller" in source.status().last_error
    assert source.status().state == "connected"


def test_spec_and_parameters():
    assert OpenVRSource.parse_spec("openvr:LHR-1234ABCD?engage=grip") == {
        "serial": "LHR-1234ABCD", "engage": "grip", "engage_mode": "toggle"}
    assert OpenVRSource.parse_spec("openvr")["serial"] == ""
    with pytest.raises(ValueError, match="engage"):
        OpenVRSource.parse_spec("openvr?engage=thumb")


def test_unavailable_names_openvr_without_the_stand_in():
    if importlib.util.find_spec("openvr") is not None:
        pytest.skip("pyopenvr is installed here")
    reason = OpenVRSource.unavailable()
    assert "openvr" in reason and "pip install 'telesim-gui[vr]'" in reason
