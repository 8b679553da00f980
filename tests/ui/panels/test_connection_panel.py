"""The connection panel swaps the pose source and (dis)connects the outputs; bad input is a
message in the panel, and the virtual controller keeps driving."""

from __future__ import annotations

import socket

import pytest

from telesim_gui.core.devices.scripts.source import ScriptedSource
from telesim_gui.core.devices.udp.udp_source import UdpPoseSource
from telesim_gui.ui.panels import ConnectionPanel
from telesim_gui.ui.panels.connection_panel import SCRIPT, UDP

from ..dialogs import answer
from .conftest import show


@pytest.fixture
def panel(qtbot, controller):
    return show(qtbot, ConnectionPanel(controller))


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def choose_udp(panel, port) -> None:
    panel.kind.setCurrentIndex(panel.kind.findData(UDP))
    panel.source_field(UDP, "host").setText("127.0.0.1")
    panel.source_field(UDP, "port").setText(str(port))


def test_connecting_udp_on_a_free_port_makes_it_the_source(panel, controller, qtbot):
    choose_udp(panel, free_udp_port())
    panel.connect_button.click()
    assert isinstance(controller.source, UdpPoseSource)
    assert controller.source.status().state == "connected"
    assert controller.runner.source is controller.source
    assert panel.message.text() == ""
    qtbot.waitUntil(lambda: "connected" in panel.source_state.text() and "udp://" in panel.source_state.text())
    udp = controller.source
    panel.disconnect_button.click()
    assert controller.source is controller.virtual
    assert udp.status().state == "disconnected"  # the port is released


def test_reconnecting_the_same_port_does_not_collide_with_itself(panel, controller, qtbot):
    choose_udp(panel, free_udp_port())
    panel.connect_button.click()
    first = controller.source
    panel.source_field(UDP, "device_id").setText("right-hand")
    panel.connect_button.click()
    assert "udp://" in answer(qtbot, panel, yes=True)  # a live source is switched only when confirmed
    assert controller.source is not first and controller.source.status().state == "connected"
    assert controller.source.device_id == "right-hand"
    assert panel.message.text() == ""


def test_a_non_numeric_port_is_a_message(panel, controller):
    choose_udp(panel, "98x0")
    panel.connect_button.click()
    assert "port: '98x0' is not a whole number" in panel.message.text()
    assert controller.source is controller.virtual


def test_a_port_in_use_is_a_message_and_the_virtual_controller_drives(panel, controller):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        choose_udp(panel, taken.getsockname()[1])
        panel.connect_button.click()
    assert "Address already in use" in panel.message.text()
    assert "virtual controller" in panel.message.text()
    assert "Traceback" not in panel.message.text()
    assert controller.source is controller.virtual


def test_a_remote_host_is_refused_with_the_sources_reason(panel, controller):
    choose_udp(panel, free_udp_port())
    panel.source_field(UDP, "host").setText("0.0.0.0")
    panel.connect_button.click()
    assert "only loopback" in panel.message.text()
    assert controller.source is controller.virtual


def test_a_scripted_hand_drives_the_pipeline(panel, controller, qtbot):
    panel.kind.setCurrentIndex(panel.kind.findData(SCRIPT))
    panel.source_field(SCRIPT, "name").setCurrentText("figure8")
    panel.connect_button.click()
    assert isinstance(controller.source, ScriptedSource)
    controller.set_engaged(True)  # the window's engage: a new device never moves the arm by itself
    qtbot.waitUntil(lambda: controller.latest.get().engaged, timeout=5000)  # the script presses engage
    panel.disconnect_button.click()
    assert controller.source is controller.virtual


def test_the_autopilot_is_a_source_and_the_box_follows_it(panel, controller):
    panel.kind.setCurrentIndex(panel.kind.findData("autopilot"))
    assert panel.connect_source()
    assert controller.source_name.startswith("autopilot")
    panel.disconnect_source()
    assert controller.source_is_virtual
    controller.use_source("autopilot")  # as the Study dock's demo toggle does
    panel.kind.setCurrentIndex(panel.kind.findData("virtual"))
    panel.poll()
    assert panel.kind.currentData() == "autopilot"
    assert "autopilot" in panel.source_state.text()


def test_output_rows_connect_and_disconnect_the_devices(panel, controller, qtbot):
    qtbot.waitUntil(lambda: "connected" in panel.robot_row.state.text())
    panel.robot_row.disconnect_button.click()
    assert controller.robot_output.status().state == "disconnected"
    sent = controller.robot_output.status().sent
    qtbot.wait(100)
    assert controller.robot_output.status().sent == sent  # nothing delivered while disconnected
    assert panel.robot_row.state.text().startswith("simulated robot: disconnected")
    panel.robot_row.connect_button.click()
    qtbot.waitUntil(lambda: controller.robot_output.status().sent > sent)
    panel.gripper_row.disconnect_button.click()
    assert controller.gripper_output.status().state == "disconnected"
    panel.gripper_row.connect_button.click()
    assert controller.gripper_output.status().state == "connected"


def test_outputs_cannot_be_reconnected_around_a_latched_estop(panel, controller, qtbot):
    panel.robot_row.disconnect_button.click()
    controller.trip_estop()
    panel.poll()
    assert not panel.robot_row.connect_button.isEnabled()
    panel.robot_row.connect()  # even called directly
    assert controller.robot_output.status().state == "disconnected"


def test_every_driver_is_listed_and_a_missing_library_says_what_to_install(panel, monkeypatch):
    from telesim_gui.core.devices import driver

    titles = [panel.outputs.kind.itemText(i) for i in range(panel.outputs.kind.count())]
    assert titles[0].startswith("Twin only") and len(titles) >= 3
    schemes = [panel.sources.kind.itemData(i) for i in range(panel.sources.kind.count())]
    assert schemes[0] == "virtual" and schemes[-1] == "autopilot"
    assert {"udp", "script", "replay", "openvr", "ros", "spacemouse"} <= set(schemes)
    # A form per driver, generated from its declared parameters.
    assert set(panel.sources.forms["udp"].fields) == {"host", "port", "device_id", "allow_remote"}
    # A driver whose package is not installed: listed, unavailable, and the form says why.
    monkeypatch.setattr(driver, "_find_spec", lambda name: None if name == "roslibpy" else object())
    from telesim_gui.core.devices import registry

    def reload_drivers() -> None:
        for kind in ("source", "output", "gripper"):
            registry.drivers(kind, refresh=True)

    reload_drivers()
    try:
        fresh = ConnectionPanel(panel.controller)
        index = fresh.sources.kind.findData("ros")
        assert fresh.sources.kind.itemText(index).endswith("(unavailable)")
        fresh.sources.choose("ros")
        assert not fresh.connect_source()
        assert "needs the Python package roslibpy" in fresh.message.text()
        assert "pip install" in fresh.message.text()
        fresh.stop()
    finally:
        monkeypatch.undo()
        reload_drivers()  # the real packages again, for the panels of later tests


def test_choosing_an_output_swaps_it_and_a_bad_one_keeps_the_current(panel, controller, qtbot):
    original = controller.robot_output
    panel.outputs.choose("twin")
    assert panel.use("output")
    qtbot.waitUntil(lambda: controller.robot_output is not original)  # a new twin output, swapped in
    qtbot.waitUntil(lambda: original.status().state == "disconnected")  # the old one closed
    before = controller.robot_output
    panel.use("gripper", "t42:/dev/no-such-port")  # asked; the pipeline refuses
    assert "stays in use" in panel.message.text() and "/dev/no-such-port" in panel.message.text()
    assert controller.gripper_spec == "sim"
    assert controller.robot_output is before and before.status().state == "connected"


def test_a_choice_left_empty_is_the_profiles(panel):
    panel.outputs.choose("ros")
    form = panel.outputs.forms["ros"]
    assert form.fields["controller"].currentText() == ""  # the profile says which controller
    assert panel.outputs.spec() == "ros://localhost:9090"
    form.fields["controller"].setCurrentText("joint_trajectory")
    form.fields["host"].setText("robot.lab")
    assert panel.outputs.spec() == "ros://robot.lab:9090?controller=joint_trajectory"


def test_the_command_lines_devices_connect_once_the_pipeline_answers(panel, controller, qtbot):
    panel.connect_at_start({"source": "script:figure8", "gripper": "t42:/dev/no-such-port"})
    qtbot.waitUntil(lambda: isinstance(controller.source, ScriptedSource))
    assert "/dev/no-such-port" in panel.message.text()  # the window opened anyway, and says why
    assert controller.gripper_spec == "sim"
