"""A network camera: MJPEG over HTTP from a server on loopback written in the test
(test_camera_media.MjpegServer). The driver shows the server's pictures; the URL reaches the
server whole, its ':' and its own ?query included; a server that stops is an error with its
reason, and when it is back on its port the pictures flow again by themselves."""

from __future__ import annotations

import socket

import pytest

from telesim_gui.core.devices import registry
from telesim_gui.core.devices.driver import DriverContext
from telesim_gui.testing.conformance import wait_until
from tests.devices.test_camera_media import MjpegServer, marker, reads_as_rgb

pytest.importorskip("cv2")

WAIT_S = 20.0  # a limit on loaded machines, never a speed claim


def open_camera(spec: str):
    return registry.open_driver("camera", spec, DriverContext(None))


def newest_number(camera) -> int | None:
    frame = camera.latest()
    return None if frame is None else marker(frame.image)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_it_shows_the_servers_pictures_and_the_url_arrives_whole():
    with MjpegServer() as server:
        camera = open_camera(f"camera:{server.url}?user=lab&size=640x480")
        assert not camera.simulated
        with camera:
            numbers = []
            assert wait_until(lambda: numbers.append(newest_number(camera)) or
                              len({n for n in numbers if n is not None}) >= 5, WAIT_S), camera.status()
            frame = camera.latest()
            status = camera.status()
        served = server.next
    assert server.requests[0] == "/video.mjpg?user=lab&size=640x480", server.requests
    seen = [n for n in numbers if n is not None]
    assert all(0 <= n < served for n in seen), (seen, served)
    assert seen == sorted(seen), "pictures out of the server's order"
    assert frame is not None and reads_as_rgb(frame.image) and frame.image.shape == (480, 640, 3)
    assert status.state == "connected" and status.captured >= 5 and not status.simulated, status


def test_a_stopped_server_is_an_error_and_its_return_brings_the_pictures_back():
    server = MjpegServer().start()
    try:
        with open_camera(f"camera:{server.url}") as camera:
            assert wait_until(lambda: camera.latest() is not None, WAIT_S), camera.status()

            server.stop()  # the camera is unplugged, its stream ends
            assert wait_until(lambda: camera.status().state == "error", WAIT_S), camera.status()
            status = camera.status()
            assert "stream stopped" in status.last_error and "reconnecting" in status.last_error, status
            assert str(server.port) in status.last_error, "the message names the camera"
            assert camera.latest() is None, "a lost camera hands out no picture"
            before = server.next

            server.start()  # on the same port
            back = wait_until(lambda: (n := newest_number(camera)) is not None and n >= before, WAIT_S)
            assert back, camera.status()
            status = camera.status()
            assert status.state == "connected" and status.counts.get("reconnects", 0) >= 1, status
    finally:
        server.stop()


def test_a_stream_that_hangs_open_is_lost_and_comes_back_when_it_sends_again():
    with MjpegServer() as server, open_camera(f"camera:{server.url}") as camera:
        assert wait_until(lambda: camera.latest() is not None, WAIT_S), camera.status()
        server.stalled.set()  # the connection stays open, no picture comes: the read times out
        assert wait_until(lambda: camera.status().state == "error", WAIT_S), camera.status()
        assert "stream stopped" in camera.status().last_error and camera.latest() is None
        before = server.next
        server.stalled.clear()
        back = wait_until(lambda: (n := newest_number(camera)) is not None and n >= before, WAIT_S)
        assert back and camera.status().state == "connected", camera.status()


def test_nothing_listening_fails_at_connect_with_the_reason():
    camera = open_camera(f"camera:http://127.0.0.1:{free_port()}/video.mjpg")
    with pytest.raises(ConnectionError, match="connection refused") as failed:
        camera.connect()
    assert "Traceback" not in str(failed.value)
    status = camera.status()
    assert status.state == "error" and "connection refused" in status.last_error, status
    camera.close()
    assert camera.status().state == "disconnected"


def test_a_server_without_that_stream_says_it_answers_but_gives_no_video():
    with MjpegServer() as server:
        camera = open_camera(f"camera:http://127.0.0.1:{server.port}/no/such/stream")
        with pytest.raises(ConnectionError, match="answers but gives no video"):
            camera.connect()
        camera.close()


def test_a_password_in_the_url_is_never_shown():
    with MjpegServer() as server:
        camera = open_camera(f"camera:http://lab:s3cret@127.0.0.1:{server.port}/no/such/stream")
        with pytest.raises(ConnectionError) as failed:
            camera.connect()
        camera.close()
    for text in (str(failed.value), camera.status().last_error, camera.name, repr(camera)):
        assert "s3cret" not in text and "lab:***@" in text, text
