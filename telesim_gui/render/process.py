"""The parent's handle on the renderer process (see child.py for the process itself).

Nothing here waits for the child: commands go through a sender thread that keeps only the
newest message of each kind, frames are read from shared memory, reports are polled. So the
GUI thread and the control loop can call any of this at any rate.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import threading
import time
import weakref

import numpy as np

from telesim_gui.core.twin.world import TwinState
from telesim_gui.render import child
from telesim_gui.render.camera import CameraView
from telesim_gui.render.child import Failed, Ready, Resize, SetCamera, SetState, Shutdown
from telesim_gui.render.frames import Frame, FrameRing

PREFER = ("auto", "egl", "tiny")


class _Sender(threading.Thread):
    """Sends commands in ticket order; while the pipe is busy, newer ones replace older ones."""

    def __init__(self, conn):
        super().__init__(name="renderer-commands", daemon=True)
        self.conn = conn
        self.cond = threading.Condition()
        self.pending: dict[type, object] = {}
        self.closing = False

    def put(self, msg) -> None:
        with self.cond:
            self.pending[type(msg)] = msg
            self.cond.notify()

    def close(self) -> None:
        with self.cond:
            self.closing = True
            self.cond.notify()

    def run(self) -> None:
        while True:
            with self.cond:
                self.cond.wait_for(lambda: self.pending or self.closing)
                if not self.pending:
                    return
                msg = min(self.pending.values(), key=lambda m: m.ticket)
                del self.pending[type(msg)]
            try:
                self.conn.send(msg)  # may block while the child is busy; only this thread waits
            except OSError:
                return  # the child is gone
            if isinstance(msg, Shutdown):
                return


class _Resources:
    """What must be released even if the handle is dropped without stop() (weakref.finalize)."""

    def __init__(self):
        self.proc = self.sender = self.reports = None
        self.ring: FrameRing | None = None
        self.old_ring: FrameRing | None = None  # still shown until the resized ring has a frame
        self.done = False

    def close(self, timeout: float = 3.0) -> None:
        if self.done:
            return
        self.done = True
        if self.sender is not None:
            self.sender.put(Shutdown(ticket=1 << 62))
            self.sender.close()
            self.sender.join(min(timeout, 0.5))
        if self.proc is not None:
            self.proc.join(timeout)
            for end in (self.proc.terminate, self.proc.kill):  # a hung child goes anyway
                if self.proc.exitcode is None:
                    end()
                    self.proc.join(1.0)
        if self.reports is not None:
            self.reports.close()
        for ring in (self.ring, self.old_ring):
            if ring is not None:
                ring.close()


class RendererProcess:
    """Draws the twin in a separate process into shared memory. Methods never block for long.

    prefer: "auto" (EGL if it loads, else TinyRenderer), "egl" (EGL or an error), "tiny".
    on_change_only: draw only after a command changed something (saves a CPU core when idle).
    """

    def __init__(self, profile_ref: str, width: int = 640, height: int = 480, prefer: str = "auto",
                 *, max_fps: float = 60.0, on_change_only: bool = False):
        if prefer not in PREFER:
            raise ValueError(f"prefer must be one of {', '.join(PREFER)}, not {prefer!r}")
        self.profile_ref = str(profile_ref)
        self.size = (int(width), int(height))
        self.prefer = prefer
        self.max_fps = max_fps
        self.on_change_only = on_change_only
        self._res = _Resources()
        self._finalizer = weakref.finalize(self, self._res.close)
        self._lock = threading.Lock()  # the ring swap on resize vs. readers in other threads
        self._tickets = itertools.count(1)
        self._renderer: str | None = None
        self._detail = ""
        self._error: str | None = None

    # --- lifetime --------------------------------------------------------------------------
    def start(self) -> None:
        if self._res.proc is not None:
            raise RuntimeError("this renderer was already started")
        ctx = mp.get_context("spawn")
        res = self._res
        res.ring = FrameRing.create(*self.size)
        cmd_out, cmd_in = ctx.Pipe(duplex=False)
        rep_out, rep_in = ctx.Pipe(duplex=False)
        proc = ctx.Process(
            target=child.main, name="telesim-renderer", daemon=True,  # daemon: ended at our exit
            args=(self.profile_ref, res.ring.name, self.prefer, self.max_fps, self.on_change_only,
                  cmd_out, rep_in))
        try:
            proc.start()
        except BaseException:
            res.close()  # frees the ring; nothing else was made yet
            raise
        res.proc = proc
        cmd_out.close()  # our copies of the child's ends, closed so a dead child reads as EOF
        rep_in.close()
        res.reports = rep_out
        res.sender = _Sender(cmd_in)
        res.sender.start()

    def stop(self, timeout: float = 3.0) -> None:
        """Ask the child to exit, then terminate / kill it; unlink the shared memory. Idempotent."""
        self._poll()
        self._res.close(timeout)

    def wait_ready(self, timeout: float = 30.0) -> bool:
        deadline = time.monotonic() + timeout
        while self._renderer is None and self._error is None and self._res.reports is not None:
            left = deadline - time.monotonic()
            if left <= 0 or self._res.done:
                break
            self._res.reports.poll(min(left, 0.1))
            self._poll()
        return self._renderer is not None and self._error is None

    def _poll(self) -> None:
        res = self._res
        if res.done or res.reports is None:
            return
        try:
            while res.reports.poll():
                msg = res.reports.recv()
                if isinstance(msg, Ready):
                    self._renderer, self._detail = msg.renderer, msg.detail
                elif isinstance(msg, Failed):
                    self._error = msg.message
        except (EOFError, OSError):
            pass  # the child closed its end: it has exited, see below
        if self._error is None and res.proc.exitcode is not None:
            self._error = f"the renderer process exited unexpectedly (exit code {res.proc.exitcode})"
        if self._error is not None:
            res.close()  # a failed child exits by itself; collect it and free the memory now

    # --- state -----------------------------------------------------------------------------
    @property
    def renderer(self) -> str | None:
        self._poll()
        return self._renderer

    @property
    def renderer_detail(self) -> str:
        self._poll()
        return self._detail

    @property
    def error(self) -> str | None:
        self._poll()
        return self._error

    @property
    def pid(self) -> int | None:
        return self._res.proc.pid if self._res.proc is not None else None

    def is_alive(self) -> bool:
        return self._res.proc is not None and self._res.proc.exitcode is None and self._res.proc.is_alive()

    @property
    def shm_names(self) -> list[str]:
        """The shared-memory blocks in use (for diagnostics and tests)."""
        return [r.name for r in (self._res.ring, self._res.old_ring) if r is not None]

    # --- commands (each returns its ticket, see wait_frame) ---------------------------------
    def _send(self, msg) -> int:
        if self._res.sender is None or self._res.done:
            return 0  # not running: nothing to draw it with
        self._res.sender.put(msg)
        return msg.ticket

    def set_state(self, state: TwinState) -> int:
        return self._send(SetState(state, next(self._tickets)))

    def set_camera(self, view: CameraView) -> int:
        return self._send(SetCamera(view, next(self._tickets)))

    def resize(self, width: int, height: int) -> int:
        """Draw at a new size from now on; frames keep the old size until the first new one."""
        if (int(width), int(height)) == self.size or self._res.ring is None or self._res.done:
            return 0
        ring = FrameRing.create(int(width), int(height))
        with self._lock:
            res = self._res
            if res.old_ring is None:
                res.old_ring = res.ring
            elif res.ring.latest_seq:
                res.old_ring.close()
                res.old_ring = res.ring
            else:
                res.ring.close()  # an in-between size that was never drawn
            res.ring = ring
            self.size = (int(width), int(height))
        return self._send(Resize(ring.width, ring.height, ring.name, next(self._tickets)))

    # --- frames ----------------------------------------------------------------------------
    def _frame(self, newer_than: int = 0) -> Frame | None:
        with self._lock:
            res = self._res
            if res.ring is None or res.ring.shm is None:
                return None
            frame = res.ring.read(newer_than)
            if frame is None and res.old_ring is not None and not res.ring.latest_seq:
                return res.old_ring.read(newer_than)
            if frame is not None and res.old_ring is not None:
                res.old_ring.close()
                res.old_ring = None
            return frame

    def latest_frame(self, newer_than: int = 0) -> tuple[int, np.ndarray] | None:
        """(frame number, HxWx3 uint8 RGB copy) of the newest whole frame, or None.

        Pass the last number you painted as `newer_than` to skip the copy when nothing is new.
        """
        frame = self._frame(newer_than)
        return (frame.seq, frame.image) if frame is not None else None

    def wait_frame(self, ticket: int = 0, timeout: float = 5.0) -> tuple[int, np.ndarray] | None:
        """The first frame drawn after the command with this ticket was applied (for screenshots)."""
        deadline = time.monotonic() + timeout
        seen = 0
        while time.monotonic() < deadline and not self._res.done:
            frame = self._frame(newer_than=seen)  # copies each new frame once, not every poll
            if frame is not None:
                if frame.ticket >= ticket:
                    return frame.seq, frame.image
                seen = frame.seq
            time.sleep(0.005)
        return None

    def stats(self) -> dict:
        """frames, mean_ms, p99_ms (draw time, last 240 frames), fps (last second), last_ms."""
        self._poll()
        with self._lock:
            rings = [r for r in (self._res.ring, self._res.old_ring) if r is not None and r.shm is not None]
            stats = next((r.stats() for r in rings if r.latest_seq), None)
        stats = stats or {"frames": 0, "mean_ms": 0.0, "p99_ms": 0.0, "fps": 0.0, "last_ms": 0.0}
        return stats | {"renderer": self._renderer, "width": self.size[0], "height": self.size[1]}

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()
