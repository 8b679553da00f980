"""Where a camera feed sends its pictures: a TCP socket on loopback that the recording's writer
process listens on, so camera frames reach the file without passing through the pipeline's
process (whose interpreter the 500 Hz loop must have to itself) or the window's thread.

TCP on 127.0.0.1 (port 0: the system picks a free one), because it works the same on every
system; a socket on loopback answers only this machine, and a random token, which the feeder
sends first, keeps other programs on it out. A connection that does not begin with the token,
or breaks the format below, is closed; one or more feeders may connect.

On a connection, after the token (TOKEN_CHARS ASCII characters), messages follow: an 8-byte
header (two little-endian uint32: the JSON's length, the data's length), a JSON object, the data.

    {"kind": "camera", "label": L, "metadata": {...}}    a camera's channel metadata, before its first frame
    {"kind": "frame", "label": L, "t": MONOTONIC, "seq": N, "width": W, "height": H, "format": "jpeg"}
                                                          + the compressed picture as the data

`t` is the capturing process's time.monotonic() at the capture; the writer turns it into session
time with the recording's t0 (the monotonic time of session t = 0).

The end: a feeder that is done closes its side (end of file). When the recording ends first, the
writer closes its own side of every connection (`finish()`): the feeder reads that end of file,
sends the pictures it has already taken and closes its side, and the writer reads each
connection to its end (up to a bound) before the file is ended — so a Stop while the cameras run
loses none of the pictures on their way.
"""

from __future__ import annotations

import contextlib
import hmac
import json
import math
import secrets
import select
import socket
import struct
import time
from dataclasses import dataclass

from telesim_gui.core.recording.camera_channel import CameraImage, label_problem

HOST = "127.0.0.1"
TOKEN_CHARS = 32
HEADER = struct.Struct("<II")
MAX_JSON = 64 << 10
MAX_DATA = 32 << 20  # a picture's bytes: far above any JPEG a camera gives
MAX_CONNECTIONS = 16
RECV_BYTES = 1 << 20


@dataclass(frozen=True)
class CameraSink:
    """How a feed reaches a recording: its writer's address and token, and the monotonic time of
    the session's t = 0 (None until the recording's opener has said it)."""

    host: str
    port: int
    token: str
    t0_monotonic: float | None = None


@dataclass(frozen=True)
class CameraAnnounced:
    label: str
    metadata: dict[str, str]


@dataclass(frozen=True)
class FrameArrived:
    t_monotonic: float
    image: CameraImage


# --- the feeder's side ------------------------------------------------------------------------
def hello(sink: CameraSink) -> bytes:
    return sink.token.encode("ascii")


def camera_message(label: str, metadata: dict[str, str]) -> bytes:
    return _message({"kind": "camera", "label": label, "metadata": {k: str(v) for k, v in metadata.items()}}, b"")


def frame_message(label: str, t_monotonic: float, seq: int, width: int, height: int, data: bytes,
                  image_format: str = "jpeg") -> bytes:
    return _message({"kind": "frame", "label": label, "t": t_monotonic, "seq": seq, "width": width,
                     "height": height, "format": image_format}, data)


def _message(head: dict, data: bytes) -> bytes:
    text = json.dumps(head, separators=(",", ":")).encode()
    return HEADER.pack(len(text), len(data)) + text + data


# --- the writer's side ------------------------------------------------------------------------
class _Connection:
    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.buffer = bytearray()
        self.trusted = False


class SinkServer:
    """The listening socket and its feeders' connections, read without ever blocking. The
    owner selects on `sockets()` and hands each readable one to `read()`."""

    def __init__(self) -> None:
        self.token = secrets.token_hex(TOKEN_CHARS // 2)
        self._listener = socket.create_server((HOST, 0), backlog=MAX_CONNECTIONS)
        self._listener.setblocking(False)
        self.host, self.port = self._listener.getsockname()[:2]
        self._connections: dict[socket.socket, _Connection] = {}
        self.refused = 0  # connections closed for a wrong token or a broken message

    def sink(self, t0_monotonic: float | None) -> CameraSink:
        return CameraSink(self.host, self.port, self.token, t0_monotonic)

    def sockets(self) -> list[socket.socket]:
        return [self._listener, *self._connections]

    def read(self, sock: socket.socket) -> list:
        """What arrived on `sock` (accepting a new feeder if it is the listener)."""
        if sock is self._listener:
            self._accept()
            return []
        connection = self._connections.get(sock)
        return [] if connection is None else self._receive(connection)[0]

    def drain(self) -> list:
        """Everything already waiting on every connection (the recording is ending: a feed that
        was stopped first has sent its last frames), without waiting for more."""
        messages: list = []
        for connection in list(self._connections.values()):
            for _ in range(1 << 12):  # bounded: a feeder still sending cannot keep this going
                arrived, more = self._receive(connection)
                messages += arrived
                if not more:
                    break
        return messages

    def finish(self, timeout: float) -> list:
        """The recording ends: no new feeder, each connected one told (our side closed), and what
        they still send read until each has closed its side or `timeout` has passed."""
        with contextlib.suppress(OSError):
            self._listener.close()
        for sock in list(self._connections):
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_WR)
        messages = self.drain()
        deadline = time.monotonic() + timeout
        while self._connections and (left := deadline - time.monotonic()) > 0:
            try:
                ready, _, _ = select.select(list(self._connections), [], [], left)
            except (OSError, ValueError):
                break
            for sock in ready:
                connection = self._connections.get(sock)
                if connection is not None:
                    messages += self._receive(connection)[0]
        return messages

    def _receive(self, connection: _Connection) -> tuple[list, bool]:
        """One read: (the whole messages it completed, whether more may be waiting)."""
        try:
            chunk = connection.sock.recv(RECV_BYTES)
        except (BlockingIOError, InterruptedError):
            return [], False
        except OSError:
            chunk = b""
        if not chunk:  # the feeder is done (or gone)
            self._close(connection)
            return [], False
        connection.buffer += chunk
        messages = self._parse(connection)
        return messages, connection.sock in self._connections

    def close(self) -> None:
        for connection in list(self._connections.values()):
            self._close(connection)
        with contextlib.suppress(OSError):
            self._listener.close()

    def _accept(self) -> None:
        try:
            sock, _ = self._listener.accept()
        except (BlockingIOError, InterruptedError, OSError):
            return
        if len(self._connections) >= MAX_CONNECTIONS:
            sock.close()
            return
        sock.setblocking(False)
        self._connections[sock] = _Connection(sock)

    def _close(self, connection: _Connection) -> None:
        self._connections.pop(connection.sock, None)
        with contextlib.suppress(OSError):
            connection.sock.close()

    def _parse(self, connection: _Connection) -> list:
        buffer, messages = connection.buffer, []
        if not connection.trusted:
            if len(buffer) < TOKEN_CHARS:
                return messages
            if not hmac.compare_digest(bytes(buffer[:TOKEN_CHARS]), self.token.encode("ascii")):
                return self._refuse(connection, messages)
            del buffer[:TOKEN_CHARS]
            connection.trusted = True
        while len(buffer) >= HEADER.size:
            json_size, data_size = HEADER.unpack_from(buffer)
            if json_size > MAX_JSON or data_size > MAX_DATA:
                return self._refuse(connection, messages)
            end = HEADER.size + json_size + data_size
            if len(buffer) < end:
                break
            message = _decode(bytes(buffer[HEADER.size:HEADER.size + json_size]),
                              bytes(buffer[HEADER.size + json_size:end]))
            del buffer[:end]
            if message is None:
                return self._refuse(connection, messages)
            messages.append(message)
        return messages

    def _refuse(self, connection: _Connection, messages: list) -> list:
        self.refused += 1
        self._close(connection)
        return messages


def _decode(text: bytes, data: bytes):
    """The message, or None if it breaks the format."""
    try:
        head = json.loads(text)
        label = head["label"]
        if not isinstance(label, str) or label_problem(label):
            return None
        if head["kind"] == "camera":
            return CameraAnnounced(label, {str(k): str(v) for k, v in dict(head["metadata"]).items()})
        if head["kind"] == "frame":
            t = float(head["t"])
            if not math.isfinite(t):
                return None
            return FrameArrived(t, CameraImage(label, data, str(head["format"]), int(head["seq"]),
                                               int(head["width"]), int(head["height"])))
    except (ValueError, KeyError, TypeError):
        return None
    return None
