"""The OpenVR source's assist input, against telesim_gui/testing/fake_openvr.py (a stand-in for
pyopenvr: no SteamVR can run here): the A button, held; none when A is the engage button."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.devices.openvr.openvr_source import OpenVRSource
from telesim_gui.testing import fake_openvr as vr
from telesim_gui.testing.conformance.waiting import wait_until
from telesim_gui.testing.fake_openvr import FakeDevice, FakeSteamVR, install

CONTROLLER = 3


@pytest.fixture
def room(monkeypatch):
    steamvr = FakeSteamVR()
    steamvr.devices[CONTROLLER] = FakeDevice("LHR-AAAA0001", matrix=np.hstack([np.eye(3), [[0.1], [1.0], [-0.2]]]))
    install(monkeypatch, steamvr)
    return steamvr


def _source(spec: str):
    source = OpenVRSource(**OpenVRSource.parse_spec(spec))
    source.connect()
    return source


def test_the_a_button_is_the_assist_input_while_held(room):
    source = _source("openvr:LHR-AAAA0001")
    try:
        assert wait_until(lambda: (s := source.latest()) is not None and s.valid and not s.assist, 5.0)
        room.press(CONTROLLER, vr.k_EButton_A)
        assert wait_until(lambda: source.latest().assist and not source.latest().engage, 5.0)
        room.press(CONTROLLER, vr.k_EButton_A, down=False)
        assert wait_until(lambda: not source.latest().assist, 5.0)
    finally:
        source.close()


def test_engaging_with_a_leaves_no_assist_input(room):
    source = _source("openvr:LHR-AAAA0001?engage=a&engage_mode=hold")
    try:
        room.press(CONTROLLER, vr.k_EButton_A)
        assert wait_until(lambda: (s := source.latest()) is not None and s.engage, 5.0)
        assert not source.latest().assist
    finally:
        source.close()
