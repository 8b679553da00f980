"""What the camera tests feed the driver, made here and checked here: 640x480 pictures that
carry their frame number as black and white blocks (which survive JPEG, so a test reads back
which picture it got) and three colour patches (so it tells RGB from BGR), video files written
with cv2.VideoWriter, and an MJPEG-over-HTTP server on loopback (multipart/x-mixed-replace, as
IP cameras and mjpg-streamer serve it) that can be stopped and started again on its port."""

from __future__ import annotations

import http.server
import socketserver
import threading
import urllib.request
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

WIDTH, HEIGHT, FPS = 640, 480, 30.0
BITS, BLOCK_W, BLOCK_H = 16, 80, 60  # two rows of eight blocks: frame numbers 0…65535
RED, GREEN, BLUE = (230, 20, 20), (20, 230, 20), (20, 20, 230)  # in RGB, at y 120…200
PATCH_Y = 160
BOUNDARY = "telesimframe"


def picture(number: int) -> np.ndarray:
    """The RGB picture of frame `number`."""
    image = np.full((HEIGHT, WIDTH, 3), 128, np.uint8)
    for bit in range(BITS):
        row, col = divmod(bit, 8)
        value = 255 if (number >> bit) & 1 else 0
        image[row * BLOCK_H:(row + 1) * BLOCK_H, col * BLOCK_W:(col + 1) * BLOCK_W] = value
    for i, colour in enumerate((RED, GREEN, BLUE)):
        image[120:200, i * 80:(i + 1) * 80] = colour
    return image


def marker(image: np.ndarray) -> int:
    """The frame number `image` carries (the middle of each block, so JPEG's edges do not count)."""
    number = 0
    for bit in range(BITS):
        row, col = divmod(bit, 8)
        y, x = row * BLOCK_H + BLOCK_H // 2, col * BLOCK_W + BLOCK_W // 2
        if image[y - 10:y + 10, x - 20:x + 20].mean() > 128:
            number |= 1 << bit
    return number


def reads_as_rgb(image: np.ndarray) -> bool:
    """The red, green and blue patches are where RGB order puts them."""
    patches = [image[PATCH_Y, i * 80 + 40].astype(int) for i in range(3)]
    return all(int(np.argmax(p)) == channel and p[channel] > 150 for channel, p in enumerate(patches))


def write_video(path: Path, frames: int, fps: float = FPS, first: int = 0) -> Path:
    """An MJPEG AVI of `frames` pictures numbered from `first`."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (WIDTH, HEIGHT))
    assert writer.isOpened(), f"cv2.VideoWriter cannot write {path}"
    for number in range(first, first + frames):
        writer.write(cv2.cvtColor(picture(number), cv2.COLOR_RGB2BGR))
    writer.release()
    return path


class _Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    allow_reuse_address = True  # started again on its port at once, past TIME_WAIT
    daemon_threads = False
    block_on_close = True  # server_close() waits until every stream has ended


class MjpegServer:
    """An MJPEG camera on 127.0.0.1: GET /video.mjpg streams pictures numbered on from where the
    last stream stopped, at `fps`. stop() ends every stream (the camera is "unplugged");
    start() serves again on the same port; while `stalled` is set the streams stay open but
    send nothing (a camera that hangs)."""

    def __init__(self, fps: float = FPS, path: str = "/video.mjpg"):
        self.fps, self.path = fps, path
        self.port = 0
        self.next = 0  # the number of the next picture served
        self.requests: list[str] = []  # the paths (with their ?query) asked for
        self._server: _Server | None = None
        self._stopping = threading.Event()
        self.stalled = threading.Event()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}{self.path}"

    def start(self) -> MjpegServer:
        self._stopping.clear()
        self._server = _Server(("127.0.0.1", self.port), self._handler())
        self.port = self._server.server_address[1]
        threading.Thread(target=self._server.serve_forever, args=(0.05,), name="mjpeg server",
                         daemon=True).start()
        return self

    def stop(self) -> None:
        server, self._server = self._server, None
        if server is not None:
            self._stopping.set()
            server.shutdown()
            server.server_close()

    def __enter__(self) -> MjpegServer:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def _handler(self):
        owner = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                owner.requests.append(self.path)
                if self.path.partition("?")[0] != owner.path:
                    self.send_error(404)
                    return
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
                self.end_headers()
                try:
                    while not owner._stopping.is_set():
                        if not owner.stalled.is_set():
                            owner._send(self.wfile)
                        owner._stopping.wait(1.0 / owner.fps)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the camera went away

            def log_message(self, *args) -> None:
                pass

        return Handler

    def _send(self, out) -> None:
        number, self.next = self.next, self.next + 1
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(picture(number), cv2.COLOR_RGB2BGR))
        assert ok
        data = jpeg.tobytes()
        out.write(f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(data)}\r\n\r\n".encode()
                  + data + b"\r\n")
        out.flush()


# --- the test material is what it says it is ---------------------------------------------------

@pytest.mark.parametrize("number", [0, 1, 5, 255, 256, 4321, 65535])
def test_a_frame_number_survives_jpeg(number):
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(picture(number), cv2.COLOR_RGB2BGR))
    decoded = cv2.cvtColor(cv2.imdecode(jpeg, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    assert marker(decoded) == number and reads_as_rgb(decoded)
    assert not reads_as_rgb(decoded[..., ::-1]), "the patches must tell RGB from BGR"


def test_the_video_file_holds_the_numbered_pictures(tmp_path):
    path = write_video(tmp_path / "numbers.avi", 10, first=7)
    capture = cv2.VideoCapture(str(path))
    numbers = []
    while (read := capture.read())[0]:
        numbers.append(marker(read[1]))
    capture.release()
    assert numbers == list(range(7, 17))


def test_the_server_streams_multipart_jpeg_pictures():
    with MjpegServer() as server, urllib.request.urlopen(server.url, timeout=10) as response:
        assert response.headers["Content-Type"] == f"multipart/x-mixed-replace; boundary={BOUNDARY}"
        head = response.read(200)
        assert head.startswith(f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n".encode())
