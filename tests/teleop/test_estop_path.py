"""The E-stop from the window's side, through a real pipeline process and a real UDP robot output
to the stand-in robot controller (core/devices/udp/udp_robot_standin.py): it never waits behind a
request, it works after the process died, and a stopped or killed process stops the robot."""

from __future__ import annotations

import os
import signal
import time

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.udp.udp_robot_standin import UdpRobotStandIn
from telesim_gui.core.teleop.client import TeleopClient
from telesim_gui.core.teleop.requests import StartRecording, StopRecording, UseOutput
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld


def wait_for(client, predicate, timeout=15.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        client.poll(wait=0.01)
        if predicate():
            return True
    return False


@pytest.fixture
def robot():
    loaded = load_profile("ur3_t42", deep=False)
    with TwinWorld(loaded.profile, loaded.urdf_path) as world:
        home = ArmKinematics(world).home
    with UdpRobotStandIn(home) as standin:
        yield standin


@pytest.fixture
def client(robot):
    c = TeleopClient(load_profile("ur3_t42", deep=False))
    c.start()
    assert c.wait_ready(120), c.error
    host, port = robot.address
    c.submit(UseOutput(f"udp-robot://{host}:{port}")).wait(15)
    assert wait_for(c, lambda: c.robot_spec.startswith("udp-robot") and c.status().hold_reason != ""
                    and "waiting" not in c.status().hold_reason and "joint states" not in c.status().hold_reason)
    yield c
    c.stop()


def _engage(c, robot):
    # Engaging takes a fresh press: a release the pipeline has not seen yet (a loaded machine)
    # makes the press no edge at all, so press again after a longer release, as a person would.
    for release_s in (0.05, 0.3, 1.0, 2.0):
        c.virtual.set_engage(False)
        wait_for(c, lambda: False, timeout=release_s)
        c.set_engaged(True)
        c.virtual.set_engage(True)
        if wait_for(c, lambda: c.status().engaged, timeout=8.0):
            break
    assert c.status().engaged, c.status().hold_reason
    n = len(robot.commands())
    assert wait_for(c, lambda: len(robot.commands()) > n + 10)


def test_the_estop_stops_the_robot_while_a_request_hangs(client, robot, tmp_path):
    c = client
    _engage(c, robot)
    fifo = tmp_path / "stalled.mcap"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # opened, never read: the writes stall
    try:
        c.submit(StartRecording(str(fifo), {})).wait(15)
        time.sleep(1.5)  # the pipe's 64 kB fill within a second at 500 Hz
        hung = c.submit(StopRecording())  # waits for a file that cannot be written
        assert not wait_for(c, lambda: hung.done, timeout=0.5)
        tripped = time.monotonic()
        c.trip_estop("test")
        stop = robot.first_stop_after(tripped, timeout=2.0)
        assert stop is not None, "the E-stop waited behind the hung request"
        time.sleep(0.2)
        assert robot.commands_sent_after(tripped) == 0
        assert not hung.done
        assert wait_for(c, lambda: c.status().estopped and c.robot_output.status().state == "stopped")
    finally:
        os.close(reader)  # the writer now fails, the recording ends and the request answers


def test_a_killed_pipeline_latches_the_window_and_restarts_latched(client, robot):
    c = client
    _engage(c, robot)
    os.kill(c.pid, signal.SIGKILL)
    assert wait_for(c, lambda: c.health == "dead")
    # Nothing in a killed process can send a stop: the robot's controller stops by its own
    # command timeout (the UR's RTDE watchdog, Baxter's joint command timeout, the stand-in's).
    assert robot.wait_for(lambda: bool(robot.timeouts), 2.0) and robot.holding
    c.trip_estop("pressed after the process died")  # never raises
    assert c.estop_latched and c.estop.latched
    assert c.status().estopped and c.status().error
    assert c.robot_output.status().state == "stopped"
    assert not c.reset_estop().ok
    c.restart()
    assert c.wait_ready(120), c.error
    assert wait_for(c, lambda: c.snapshot is not None)
    assert c.estop_latched and c.status().estopped  # a restart starts latched
    assert wait_for(c, lambda: c.robot_spec.startswith("udp-robot"))  # the robot connected again
    assert not c.status().engaged
    c.reset_estop().wait(10)
    assert wait_for(c, lambda: not c.estop_latched)
    assert not c.status().engaged and not c.status().operator_enabled  # nothing moves until engaged


def test_sigterm_of_the_pipeline_process_stops_the_robot(client, robot):
    c = client
    _engage(c, robot)
    asked = time.monotonic()
    os.kill(c.pid, signal.SIGTERM)
    assert robot.first_stop_after(asked, timeout=5.0) is not None
    assert wait_for(c, lambda: c.health == "dead")
    assert c.estop_latched


def test_a_window_that_goes_away_stops_the_robot(client, robot):
    c = client
    _engage(c, robot)
    gone = time.monotonic()
    c._estop_conn.close()  # as when the window's process dies: its end of the E-stop pipe closes
    assert robot.first_stop_after(gone, timeout=5.0) is not None
    assert wait_for(c, lambda: c.health == "dead")
