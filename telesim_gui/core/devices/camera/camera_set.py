"""The cameras a window shows (the study's front and side views): opened from their specs,
closed, one swapped for another, each one's health in a line (camera_report.py).

Nothing here waits on a camera. connect() blocks while a camera opens — a stream that does not
answer takes seconds — so each camera is opened on a thread of its own and says "opening…"
meanwhile; a camera closes on one too when it is removed. Whoever shows the pictures asks
latest(), which never waits, so a slow or stalled camera never slows its caller.

A spec that names no camera is refused before anything is opened, with one message. A camera
that cannot be opened (not plugged in, its server down) stays in the set with its reason, so the
experimenter sees which one and why, and the others open as usual; reopen() tries it again
(connect() itself does not retry: a typo such as camera:7 would retry for ever). A camera lost
after it opened reconnects by itself (camera.py).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable

from telesim_gui.core.devices.camera.camera import JOIN_S, Camera
from telesim_gui.core.devices.camera.camera_report import CameraReport, shown_spec, without_name
from telesim_gui.core.devices.camera.frame import CameraFrame
from telesim_gui.core.devices.driver import DriverContext

MAX_CAMERAS = 4  # each decodes on its own share of a core; a dock shows four at most usefully
MAX_SPEC_CHARS = 2000


def open_camera(spec: str) -> Camera:
    """The camera `spec` names, not yet connected; ValueError with one message for people."""
    from telesim_gui.core.devices import registry

    try:
        camera = registry.open_driver("camera", spec, DriverContext(None))
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plug-in's surprise is still one message
        raise ValueError(f"{shown_spec(spec)}: not a camera spec ({type(exc).__name__}: {exc})") from None
    if not isinstance(camera, Camera):
        raise ValueError(f"{shown_spec(spec)}: its driver is not a camera")
    return camera


def spec_problem(spec: str) -> str | None:
    """Why `spec` names no camera, or None; checked without opening anything."""
    try:
        open_camera(spec)
    except ValueError as exc:
        return _said(exc, spec)
    return None


class _Entry:
    """One camera of the set. `opening` and `failed` are written by its opening thread, under
    the set's lock."""

    def __init__(self, spec: str, camera: Camera):
        self.spec = spec
        self.camera = camera
        self.opening = False
        self.failed: str | None = None  # why connect() failed; None once it opened


class CameraSet:
    def __init__(self, opener: Callable[[str], Camera] = open_camera):
        self._open = opener
        self._lock = threading.Lock()
        self._entries: list[_Entry] = []
        self._closing: list[threading.Thread] = []

    # --- which cameras ------------------------------------------------------------------------

    @property
    def specs(self) -> list[str]:
        with self._lock:
            return [e.spec for e in self._entries]

    def open(self, specs: Iterable[str]) -> list[str]:
        """Add every camera of `specs`; one message for each that was refused (the rest open)."""
        problems = []
        for spec in specs:
            problem = self.add(spec)
            if problem:
                problems.append(problem)
        return problems

    def add(self, spec: str) -> str | None:
        """Open the camera `spec` names (on a thread of its own); why not, or None."""
        spec = (spec or "").strip()
        problem = self._refused(spec)
        if problem:
            return problem
        try:
            camera = self._open(spec)
        except ValueError as exc:
            return _said(exc, spec)
        entry = _Entry(spec, camera)
        with self._lock:
            if any(e.spec == spec for e in self._entries):  # added meanwhile, from another thread
                return f"{shown_spec(spec)} is open already"
            self._entries.append(entry)
        self._start_opening(entry)
        return None

    def remove(self, spec: str) -> bool:
        """Close the camera `spec` names (on a thread of its own) and drop it; False if none."""
        with self._lock:
            entry = self._find(spec)
            if entry is None:
                return False
            self._entries.remove(entry)
        self._close_later(entry.camera)
        return True

    def swap(self, old: str, new: str) -> str | None:
        """Put the camera `new` names where `old` is; why not, or None. A refused `new` leaves
        `old` as it was."""
        new = (new or "").strip()
        if new == old:
            return None if self._find(old) is not None else f"{shown_spec(old)} is not open"
        problem = self._refused(new, replacing=True)
        if problem:
            return problem
        try:
            camera = self._open(new)
        except ValueError as exc:
            return _said(exc, new)
        entry = _Entry(new, camera)
        with self._lock:
            current = self._find(old)
            if current is None:
                return f"{shown_spec(old)} is not open"
            if any(e.spec == new for e in self._entries):
                return f"{shown_spec(new)} is open already"
            self._entries[self._entries.index(current)] = entry
        self._close_later(current.camera)
        self._start_opening(entry)
        return None

    def reopen(self, spec: str) -> bool:
        """Try again to open a camera that could not be opened; False if there is none such."""
        with self._lock:
            entry = self._find(spec)
            if entry is None or entry.opening or entry.failed is None:
                return False
        self._start_opening(entry)
        return True

    def close(self) -> None:
        """Close every camera, at once (each closes on a thread; together they take as long as
        the slowest, at most about a second). The set can be opened again after."""
        with self._lock:
            entries, self._entries = self._entries, []
        for entry in entries:
            self._close_later(entry.camera)
        with self._lock:
            closing, self._closing = self._closing, []
        for thread in closing:
            thread.join(JOIN_S + 0.5)

    # --- what they show ---------------------------------------------------------------------

    def latest(self, spec: str) -> CameraFrame | None:
        """The camera's newest frame, or None (opening, lost, not open). Never waits."""
        entry = self._find(spec)
        return None if entry is None else entry.camera.latest()

    def camera(self, spec: str) -> Camera | None:
        entry = self._find(spec)
        return None if entry is None else entry.camera

    def report(self, spec: str) -> CameraReport | None:
        entry = self._find(spec)
        return None if entry is None else self._report(entry)

    def reports(self) -> list[CameraReport]:
        with self._lock:
            entries = list(self._entries)
        return [self._report(e) for e in entries]

    # --- inside -------------------------------------------------------------------------------

    def _refused(self, spec: str, replacing: bool = False) -> str | None:
        if not spec:
            return "say which camera, e.g. camera:0, camera:file=PATH or camera:http://HOST/PATH"
        if len(spec) > MAX_SPEC_CHARS:
            return f"{shown_spec(spec[:60])}…: a camera spec is at most {MAX_SPEC_CHARS} characters"
        with self._lock:
            if any(e.spec == spec for e in self._entries):
                return f"{shown_spec(spec)} is open already"
            if not replacing and len(self._entries) >= MAX_CAMERAS:
                return (f"{shown_spec(spec)}: {MAX_CAMERAS} cameras are open, the most the window shows; "
                        "remove one first")
        return None

    def _find(self, spec: str) -> _Entry | None:
        # Called with and without the lock: reading the list is safe, it is only ever replaced
        # or changed by one assignment at a time.
        for entry in list(self._entries):
            if entry.spec == spec:
                return entry
        return None

    def _report(self, entry: _Entry) -> CameraReport:
        with self._lock:
            opening, failed = entry.opening, entry.failed
        camera, spec = entry.camera, shown_spec(entry.spec)
        if opening:
            return CameraReport(spec, "opening", simulated=camera.simulated)
        status = camera.status()
        message = without_name(status.last_error, camera.name)
        if failed is not None:
            return CameraReport(spec, "error", message=without_name(failed, camera.name), can_retry=True,
                                simulated=camera.simulated)
        return CameraReport(spec, status.state, status.fps, status.dropped, message, simulated=camera.simulated)

    def _start_opening(self, entry: _Entry) -> None:
        with self._lock:
            entry.opening, entry.failed = True, None
        threading.Thread(target=self._connect, args=(entry,), name=f"opening {shown_spec(entry.spec)}",
                         daemon=True).start()

    def _connect(self, entry: _Entry) -> None:
        failed = None
        try:
            entry.camera.connect()
        except ConnectionError as exc:
            failed = str(exc)
        except Exception as exc:  # noqa: BLE001 - a plug-in's surprise: one message, never a traceback
            failed = f"{entry.camera.name}: cannot be opened ({type(exc).__name__}: {exc})"
        with self._lock:
            entry.opening, entry.failed = False, failed

    def _close_later(self, camera: Camera) -> None:
        # Daemon: a capture thread stuck in a stalled network read must not keep the app alive.
        thread = threading.Thread(target=camera.close, name=f"closing {camera.name}", daemon=True)
        thread.start()
        with self._lock:
            self._closing = [t for t in self._closing if t.is_alive()] + [thread]


def _said(exc: ValueError, spec: str) -> str:
    """The refusal's message, a password in the spec it quotes shown as ***."""
    return str(exc).replace(spec, shown_spec(spec))
