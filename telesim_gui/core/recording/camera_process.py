"""CameraProcess: `run`'s cameras, opened, encoded and fed to the recording by a process of
their own.

`run` is the pipeline's process: decoding a camera's video and encoding its JPEGs there would
share the 500 Hz loop's interpreter (a few ms of Python-held work per picture, 60 pictures a
second for two cameras). So the cameras live in a spawned process that opens them from their
specs, says which opened (or why not), and, once the recording's sink is known, runs a
CameraFeed (camera_feed.py) that sends their pictures straight to the recording's writer process
(camera_sink.py). Nothing of a picture passes through the pipeline's process.

Like the writer, it runs above ordinary priority (process_priority.py): under load a camera
whose capture thread is not run misses pictures no feed can get back.

It stops when told (`stop()`: the feed sends what it has taken, then the cameras close), and
when its parent dies, however it dies: its command pipe then reads end of file.

The recording layer opens no device itself: `opener(spec) -> camera` is handed in by whoever
composes the two (core/rig/build.py hands in the camera driver's `open_camera`), and it reaches
the child by reference, like any function a spawned process is given.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from telesim_gui.core.recording.camera_feed import CameraFeed, CameraFeedStatus
from telesim_gui.core.recording.camera_sink import CameraSink
from telesim_gui.core.recording.process_priority import raise_priority
from telesim_gui.core.recording.writer_process import follow_the_parent
from telesim_gui.core.recording.writer_start import children_allowed

STATUS_S = 0.25  # how often the feed's counts come back
OPEN_TIMEOUT_S = 60.0  # a spawn (imports, OpenCV) takes ~1 s; a stream that does not answer 5 s more


@dataclass(frozen=True)
class _Opened:
    problems: dict  # label -> why its camera did not open; empty: all opened


@dataclass(frozen=True)
class _Feed:
    sink: CameraSink


@dataclass(frozen=True)
class _Stop:
    pass


@dataclass(frozen=True)
class _Statuses:
    statuses: dict  # label -> CameraFeedStatus
    final: bool = False


class CameraProcess:
    """`cameras`: spec by label. The process starts at once and opens them; `wait_opened()`
    says which did not."""

    def __init__(self, cameras: Mapping[str, str], opener: Callable[[str], object], fps: float = 30.0,
                 quality: int = 80) -> None:
        self.cameras = dict(cameras)
        ctx = mp.get_context("spawn")
        control_in, self._control = ctx.Pipe(duplex=False)
        self._status, status_out = ctx.Pipe(duplex=False)
        self._process = ctx.Process(target=main, name="telesim-cameras", daemon=True,
                                    args=(control_in, status_out, self.cameras, opener, fps, quality))
        with children_allowed():
            self._process.start()
        for conn in (control_in, status_out):  # the child's ends: a dead child reads as end of file
            conn.close()
        self._statuses: dict[str, CameraFeedStatus] = {}
        self._opened: dict | None = None
        self._final = False
        self._stopped = False

    def wait_opened(self, timeout: float = OPEN_TIMEOUT_S) -> dict[str, str]:
        """Why each camera that did not open did not, by label; empty when all are open."""
        deadline = time.monotonic() + timeout
        while self._opened is None and time.monotonic() < deadline:
            if not self._status.poll(min(0.25, max(deadline - time.monotonic(), 0.0))):
                if not self._process.is_alive():
                    break
                continue
            self._read()
        if self._opened is None:
            return {label: f"camera {label}: the camera process did not start" for label in self.cameras}
        return {label: why for label, why in self._opened.items() if why}

    def feed(self, sink: CameraSink) -> None:
        """Start sending the cameras' pictures to the recording at `sink`."""
        with contextlib.suppress(OSError, ValueError):  # a child gone: statuses() says nothing came
            self._control.send(_Feed(sink))

    def statuses(self) -> dict[str, CameraFeedStatus]:
        """Each camera's feed counts as last heard (final once stop() returned)."""
        self._read()
        return dict(self._statuses)

    def stop(self, timeout: float = 10.0) -> None:
        """The feed sends what it has encoded, the cameras close, the process ends. Twice is once."""
        if self._stopped:
            return
        self._stopped = True
        deadline = time.monotonic() + timeout
        with contextlib.suppress(OSError, ValueError):
            self._control.send(_Stop())
        while not self._final and self._process.is_alive() and time.monotonic() < deadline:
            if self._status.poll(0.1):
                self._read()
        self._read()
        self._process.join(max(deadline - time.monotonic(), 0.5))
        if self._process.is_alive():
            self._process.kill()
            self._process.join(1.0)
        for conn in (self._control, self._status):
            with contextlib.suppress(OSError):
                conn.close()

    def _read(self) -> None:
        try:
            while not self._status.closed and self._status.poll():
                message = self._status.recv()
                if isinstance(message, _Opened):
                    self._opened = {label: message.problems.get(label) for label in self.cameras}
                elif isinstance(message, _Statuses):
                    self._statuses, self._final = dict(message.statuses), message.final
        except (EOFError, OSError):
            pass


# --- the child ----------------------------------------------------------------------------------
def main(control, status, cameras: dict, opener, fps: float, quality: int) -> None:
    follow_the_parent()  # a Ctrl+C for `run` stops it through `run`, which stops the feed first
    raise_priority()  # as the writer's, before the cameras' threads start: they inherit it
    opened, problems = _open_all(cameras, opener)
    feed = None
    try:
        _send(status, _Opened(problems))
        request = _next(control, None)
        if isinstance(request, _Feed) and not problems:
            feed = CameraFeed(opened, request.sink, fps, quality)
            while not isinstance(_next(control, STATUS_S), _Stop | type(None)):
                _send(status, _Statuses(feed.status()))
    finally:
        if feed is not None:
            feed.stop()
        for camera in opened.values():
            with contextlib.suppress(Exception):
                camera.close()
        _send(status, _Statuses(feed.status() if feed is not None else {}, final=True))


def _open_all(cameras: dict, opener) -> tuple[dict, dict]:
    opened, problems = {}, {}
    for label, spec in cameras.items():
        try:
            camera = opener(spec)
            camera.connect()
        except (ValueError, ConnectionError) as exc:
            problems[label] = str(exc)
            continue
        except Exception as exc:  # noqa: BLE001 - a plug-in's surprise is still one message
            problems[label] = f"{spec}: cannot be opened ({type(exc).__name__}: {exc})"
            continue
        opened[label] = camera
    return opened, problems


_WAITING = object()


def _next(control, timeout: float | None):
    """The next request; None once the parent is gone or stopped asking; _WAITING if none came."""
    try:
        if timeout is not None and not control.poll(timeout):
            return _WAITING
        return control.recv()
    except (EOFError, OSError):
        return None


def _send(status, message) -> None:
    with contextlib.suppress(OSError, ValueError):  # the parent is gone: nobody to tell
        status.send(message)
