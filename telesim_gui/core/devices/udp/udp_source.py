"""UDP pose stream source (docs/pose-stream.md): one UTF-8 JSON object per datagram.

Anything on the network can send to this port, so every datagram is treated as hostile: the parser
is a pure function that returns either a PoseSample or the reason it was dropped, never raises,
and the receiver thread survives whatever arrives. Only the datagram *format* and the sample's
freshness are checked here; plausibility (quaternion norm, time going backwards, jumps) is the
pipeline's input guard's job.

Freshness: flooded, the parser (a few thousand datagrams/s beside the pipeline) falls behind and
every datagram read is seconds old though its `t` still increases. So the receiver reads everything waiting and parses from the
newest back until one passes (the older ones: "superseded", unparsed), and dates it on the
sender's own clock (sender_clock.py): older than MAX_SAMPLE_AGE_S, it is "stale", not published,
and if only stale samples come the pipeline's watchdog holds the arm.
"""

from __future__ import annotations

import contextlib
import ipaddress
import json
import math
import selectors
import socket
import time
from collections import deque
from dataclasses import replace
from urllib.parse import parse_qs, urlsplit

import numpy as np

from telesim_gui.core.devices.device_thread import DeviceThread
from telesim_gui.core.devices.driver import Param
from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.udp.sender_clock import CLOCK_JUMP_S, SenderClock
from telesim_gui.core.messages.sample import PoseSample

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 9870
MAX_DATAGRAM = 2048  # bytes; larger ones are dropped as "too_large"
FORMAT_VERSION = 1
FRAMES = ("steamvr", "robot")

DROP_REASONS = (
    "too_large",
    "not_utf8",
    "not_json",
    "not_object",
    "missing_field",
    "wrong_type",
    "non_finite",
    "bad_value",  # right type, outside its set: grip not in 0..1, frame not steamvr/robot
    "bad_version",
    "other_id",
    "internal_error",  # a bug in this module, counted rather than killing the receiver
)
# Well-formed samples that are not followed, counted in status().dropped beside DROP_REASONS;
# none of them means the sender is broken.
SUPERSEDED = "superseded"  # not parsed: a newer datagram was waiting behind it
STALE = "stale"  # older than MAX_SAMPLE_AGE_S on the sender's clock (or its clock restarted)
FUTURE = "future"  # ahead of the sender's clock as estimated: its clock jumped, or a bogus t
SKIP_REASONS = (SUPERSEDED, STALE, FUTURE)

# A sample older than this is never followed. 50 ms is 25 cycles at 500 Hz and 4–5 tracker
# frames at 90 Hz: past it, the arm would be steered from where the hand has already left.
MAX_SAMPLE_AGE_S = 0.05

_RECV_BUFFER = 65536  # > MAX_DATAGRAM, so an oversized datagram is seen whole, not truncated
_POLL_S = 0.1  # wait timeout: the bound on noticing close() should the wake-up datagram be lost
_SOCKET_RCVBUF = 1 << 20  # ask for 1 MiB so bursts are not lost in the kernel (it may cap it)
_DRAIN_MAX = 4096  # datagrams read per wake-up at most: a flood cannot keep the receiver reading
_PARSE_MAX = 64  # of those, the newest parsed at most; a burst of garbage cannot stall it either


class _Drop(Exception):
    def __init__(self, reason: str) -> None:
        self.reason = reason


def _reject_constant(name: str):
    # Python's json accepts NaN/Infinity/-Infinity although JSON has no such literals, so a
    # datagram holding one is malformed wherever it appears (even in an unknown field).
    raise _Drop("non_finite")


def _number(obj: dict, key: str) -> float:
    value = obj[key]
    # bool is an int subclass, but `true` is not a number in a pose.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _Drop("wrong_type")
    try:
        result = float(value)
    except OverflowError:  # an integer literal too large for a double
        raise _Drop("non_finite") from None
    if not math.isfinite(result):  # 1e999 parses to inf
        raise _Drop("non_finite")
    return result


def _vector(obj: dict, key: str, length: int) -> np.ndarray:
    value = obj[key]
    if not isinstance(value, list) or len(value) != length:
        raise _Drop("wrong_type")
    array = np.array([_number(value, i) for i in range(length)], dtype=float)
    # The same sample is handed to every pipeline cycle until a newer one arrives; a consumer
    # mutating it in place would corrupt it for the others.
    array.flags.writeable = False
    return array


def _bool(obj: dict, key: str) -> bool:
    value = obj[key]
    if not isinstance(value, bool):
        raise _Drop("wrong_type")
    return value


def _string(obj: dict, key: str) -> str:
    value = obj[key]
    if not isinstance(value, str):
        raise _Drop("wrong_type")
    return value


_REQUIRED = ("v", "id", "t", "p", "q", "grip", "engage", "valid", "frame")


def _parse(data: bytes, device_id: str | None, received: float) -> PoseSample:
    if len(data) > MAX_DATAGRAM:
        raise _Drop("too_large")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise _Drop("not_utf8") from None
    try:
        obj = json.loads(text, parse_constant=_reject_constant)
    except (ValueError, RecursionError):  # RecursionError: "[[[[…" nested past the C limit
        raise _Drop("not_json") from None
    if not isinstance(obj, dict):
        raise _Drop("not_object")
    # The version first: a future format may lack or redefine the other fields.
    if "v" not in obj:
        raise _Drop("missing_field")
    version = obj["v"]
    if isinstance(version, bool) or not isinstance(version, int):
        raise _Drop("wrong_type")
    if version != FORMAT_VERSION:
        raise _Drop("bad_version")
    if any(key not in obj for key in _REQUIRED):
        raise _Drop("missing_field")
    ident = _string(obj, "id")
    if device_id is not None and ident != device_id:
        raise _Drop("other_id")

    t = _number(obj, "t")
    position = _vector(obj, "p", 3)
    orientation = _vector(obj, "q", 4)
    grip = _number(obj, "grip")
    engage = _bool(obj, "engage")
    valid = _bool(obj, "valid")
    frame = _string(obj, "frame")
    if not 0.0 <= grip <= 1.0 or frame not in FRAMES:
        raise _Drop("bad_value")
    return PoseSample(
        t=t,
        position=position,
        orientation=orientation,
        grip=grip,
        engage=engage,
        valid=valid,
        frame=frame,  # type: ignore[arg-type]  # checked against FRAMES above
        received=received,
    )


def parse_datagram(
    data: bytes, device_id: str | None, received: float | None = None
) -> PoseSample | str:
    """One datagram -> a PoseSample, or the drop reason (one of DROP_REASONS). Never raises.

    `device_id=None` accepts any id. `received` defaults to time.monotonic() now.
    """
    if received is None:
        received = time.monotonic()
    try:
        return _parse(data, device_id, received)
    except _Drop as drop:
        return drop.reason


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name other than localhost: we cannot know without resolving
        return False


class UdpPoseSource(PoseSource):
    """Listens on host:port for pose datagrams of one device (or any, if device_id is None)."""

    SCHEME, TITLE = "udp", "UDP tracker (JSON)"
    PARAMS = (
        Param("host", default=DEFAULT_HOST, where="host", help="address to listen on (loopback unless allow_remote)"),
        Param("port", int, DEFAULT_PORT, where="port", help="UDP port"),
        Param("device_id", default=None, key="id", help="listen to this device id only (empty: any)"),
        Param("allow_remote", bool, False, key="remote", help="listen on a non-loopback interface"),
    )

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        device_id: str | None = None,
        allow_remote: bool = False,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"UDP port must be an integer 0..65535, got {port!r}")
        if device_id is not None and not isinstance(device_id, str):
            raise ValueError(f"device id must be a string, got {device_id!r}")
        if not allow_remote and not _is_loopback(host):
            # Anyone who can reach this port can move the robot: opening it to the network must
            # be a deliberate choice, not a typo.
            raise ValueError(
                f"refusing to listen on {host or 'all interfaces'!r}: only loopback addresses "
                "(127.0.0.0/8, ::1, localhost) are allowed unless remote listening is explicitly "
                "enabled (add ?remote=true to the spec)"
            )
        query = f"?id={device_id}" if device_id is not None else ""
        shown = f"[{host}]" if ":" in host else host
        super().__init__(f"udp://{shown}:{port}{query}")
        self.host = host
        self.port = port
        self.device_id = device_id
        self._sock: socket.socket | None = None
        self._worker = DeviceThread()
        self._stop = self._worker.stopping  # what the thread waits on
        self._address: tuple[str, int] | None = None

    @property
    def address(self) -> tuple[str, int] | None:
        """The (host, port) actually bound — port 0 becomes the ephemeral port; None if closed."""
        return self._address

    def connect(self) -> None:
        if self._worker.started:
            if self._worker.running:
                return  # already listening
            self.close()  # the receiver died (status "error"): start over cleanly
        self._reset()
        try:
            family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
            sock = socket.socket(family, socket.SOCK_DGRAM)
        except OSError as exc:
            self._set_state("error", f"cannot open a UDP socket: {exc}")
            raise
        try:
            # A smaller buffer only loses bursts; not a reason to refuse to listen.
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _SOCKET_RCVBUF)
            sock.bind((self.host, self.port))
            sock.setblocking(False)  # the receiver waits in a selector and then drains
        except OSError as exc:
            sock.close()
            self._set_state("error", f"cannot listen on {self.host}:{self.port}: {exc}")
            raise
        self._sock = sock
        self._address = sock.getsockname()[:2]
        self._set_state("connected")
        self._worker.start(self._run, f"pose {self.name}")

    def close(self) -> None:
        self._worker.stop(timeout=1.0, wake=self._wake)
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._address = None
        with self._lock:
            failed = self._state == "error"
        if not failed:  # keep "error" visible after a failure; close() is not a recovery
            self._set_state("disconnected")

    def _wake(self) -> None:
        """Unblock the receiver's recv() at once with an empty datagram to our own port."""
        if self._sock is None or self._address is None:
            return
        host, port = self._address
        host = {"0.0.0.0": "127.0.0.1", "::": "::1"}.get(host, host)  # wildcard: reach it locally
        with contextlib.suppress(OSError):  # then the recv timeout ends the thread instead
            self._sock.sendto(b"", (host, port))

    def _run(self) -> None:
        sock = self._sock
        assert sock is not None
        buffer = bytearray(_RECV_BUFFER)
        clock = SenderClock()  # one sender per source: with no device id, all share one clock
        with selectors.DefaultSelector() as selector:
            selector.register(sock, selectors.EVENT_READ)
            while not self._stop.is_set():
                if not selector.select(_POLL_S):
                    continue
                try:
                    waiting, count = self._drain(sock, buffer)
                except OSError as exc:
                    if not self._stop.is_set():
                        self._set_state("error", f"receiving on {self.name} failed: {exc}")
                    return
                if self._stop.is_set():  # our own wake-up (or a late datagram): not counted
                    return
                if count:
                    self._take_newest(waiting, count, clock)

    def _drain(self, sock: socket.socket, buffer: bytearray) -> tuple[deque, int]:
        """Read every datagram waiting (up to _DRAIN_MAX): the newest _PARSE_MAX, and how many."""
        view = memoryview(buffer)
        newest: deque[tuple[bytes, float]] = deque(maxlen=_PARSE_MAX)
        count = 0
        while count < _DRAIN_MAX:
            try:
                size = sock.recv_into(buffer)
            except BlockingIOError:
                break
            except ConnectionResetError:
                continue  # Windows reports an earlier ICMP "port unreachable" this way
            newest.append((bytes(view[:size]), time.monotonic()))
            count += 1
        return newest, count

    def _take_newest(self, waiting: deque, count: int, clock: SenderClock) -> None:
        """Publish the newest datagram that parses and is fresh; count the others by reason."""
        looked = 0
        for data, received in reversed(waiting):
            looked += 1
            try:
                result = parse_datagram(data, self.device_id, received)
            except Exception as exc:  # a parser bug must not kill the receiver; tests catch it
                self._note_error(f"internal error parsing a datagram: {exc!r}")
                result = "internal_error"
            if isinstance(result, str):
                self._drop(result)
                continue
            # Every sample dates the sender's clock, even one that is not followed.
            age = clock.age(result.t, received)
            if age > MAX_SAMPLE_AGE_S:
                self._drop(STALE)  # an older datagram is older still, unless this t was bogus
            elif age < -CLOCK_JUMP_S:
                self._drop(FUTURE)
            else:
                self._supersede(count - looked)
                self._publish(replace(result, measured=received - age))
                return
        self._supersede(count - looked)

    def _supersede(self, n: int) -> None:
        if n > 0:  # the counter would otherwise show "superseded 0"
            with self._lock:
                self._dropped[SUPERSEDED] += n


def parse_source_url(url: str) -> dict:
    """`udp://HOST:PORT?id=ID` -> {"host", "port", "device_id"}; ValueError says what is wrong.

    The port defaults to 9870 and the id to None (any device).
    """
    try:
        parts = urlsplit(url)
    except ValueError as exc:
        raise ValueError(f"bad UDP source {url!r}: {exc}") from None
    if parts.scheme != "udp":
        raise ValueError(f"bad UDP source {url!r}: expected udp://HOST:PORT?id=ID")
    host = parts.hostname
    if not host:
        raise ValueError(f"bad UDP source {url!r}: missing host, e.g. udp://127.0.0.1:9870")
    try:
        port = parts.port
    except ValueError:
        raise ValueError(f"bad UDP source {url!r}: the port must be a number 0..65535") from None
    if parts.path not in ("", "/") or parts.fragment:
        raise ValueError(f"bad UDP source {url!r}: unexpected path {parts.path!r}")
    try:
        query = parse_qs(parts.query, keep_blank_values=True, strict_parsing=bool(parts.query))
    except ValueError:
        raise ValueError(f"bad UDP source {url!r}: malformed query {parts.query!r}") from None
    unknown = sorted(set(query) - {"id"})
    if unknown:
        raise ValueError(f"bad UDP source {url!r}: unknown option(s) {', '.join(unknown)}; only id")
    ids = query.get("id")
    if ids is not None and (len(ids) != 1 or not ids[0]):
        raise ValueError(f"bad UDP source {url!r}: give exactly one non-empty id=ID")
    return {
        "host": host,
        "port": DEFAULT_PORT if port is None else port,
        "device_id": ids[0] if ids else None,
    }
