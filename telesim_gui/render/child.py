"""The renderer process: its messages and its main loop (runs in a spawned child, no Qt).

It builds its own copy of the twin from the profile, mirrors the state the parent sends and
draws frames into the shared ring as fast as it may (capped), never waiting for a reader.
Every message carries a ticket (increasing); each frame records the newest ticket applied
before it was drawn, so the parent can tell when a frame shows what it asked for.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections import deque
from dataclasses import dataclass
from multiprocessing import connection, parent_process

import numpy as np

from telesim_gui.core.twin.bullet import p
from telesim_gui.core.twin.world import TwinState
from telesim_gui.render.backend import build_world
from telesim_gui.render.camera import CameraView, preset
from telesim_gui.render.frames import FrameRing


@dataclass
class SetState:
    state: TwinState
    ticket: int = 0


@dataclass
class SetCamera:
    view: CameraView
    ticket: int = 0


@dataclass
class Resize:
    width: int
    height: int
    ring_name: str
    ticket: int = 0


@dataclass
class Shutdown:
    ticket: int = 0


@dataclass
class Ready:  # child -> parent, once the first frame is in the ring
    renderer: str  # "egl" | "tiny"
    detail: str


@dataclass
class Failed:  # child -> parent, one line for people; the child exits after sending it
    message: str


def _draw(cid: int, renderer: int, ring: FrameRing, view: CameraView) -> np.ndarray:
    w, h = ring.width, ring.height
    _, _, rgba, _, _ = p.getCameraImage(
        w, h, view.view_matrix(), view.projection_matrix(w / h), renderer=renderer,
        flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=cid)
    return np.asarray(rgba, np.uint8).reshape(h, w, 4)


def main(ref: str, ring_name: str, prefer: str, max_fps: float, on_change_only: bool,
         commands: connection.Connection, reports: connection.Connection) -> None:
    """The child's entry point. Reports Ready or Failed, never a traceback."""
    world = ring = None
    if not os.environ.get("TELESIM_RENDER_VERBOSE"):
        quiet = os.open(os.devnull, os.O_WRONLY)
        for fd in (1, 2):  # C libraries chatter here (GL banners); the parent gets messages instead
            os.dup2(quiet, fd)
    try:
        from telesim_gui.core.config.problems import ProfileInvalid
        from telesim_gui.core.config.registry import load_profile

        try:
            loaded = load_profile(ref, deep=False)
        except ProfileInvalid as exc:
            reports.send(Failed(f"robot profile '{ref}' is invalid: " + "; ".join(map(str, exc.problems))))
            return
        ring = FrameRing.attach(ring_name)
        world, renderer, kind, detail = build_world(loaded.profile, loaded.urdf_path, prefer)
        view = preset(loaded.profile, aspect=ring.width / ring.height)
        _Loop(world, ring, renderer, view, max_fps, on_change_only, commands, reports).run(kind, detail)
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        pass  # the parent went away or asked us to stop: nobody to tell
    except Exception as exc:  # the one place that turns any failure into a line
        with contextlib.suppress(OSError):  # the parent may be gone too
            reports.send(Failed(f"renderer failed: {type(exc).__name__}: {exc}"))
    finally:
        if world is not None:
            world.close()
        if ring is not None:
            ring.close()


class _Loop:
    def __init__(self, world, ring, renderer, view, max_fps, on_change_only, commands, reports):
        self.world, self.ring, self.renderer, self.view = world, ring, renderer, view
        self.period = 1.0 / max_fps
        self.on_change_only = on_change_only
        self.commands, self.reports = commands, reports
        self.ticket = 0
        self.frames = 0
        self.times: deque[float] = deque(maxlen=240)  # render ms, for mean / p99
        self.stamps: deque[float] = deque(maxlen=240)  # when each frame was published, for fps

    def run(self, kind: str, detail: str) -> None:
        parent = parent_process()
        waitables = [self.commands] + ([parent.sentinel] if parent is not None else [])
        self.render()
        self.reports.send(Ready(kind, detail))
        due = time.monotonic() + self.period
        dirty = False
        # Checking the parent every turn means a killed app never leaves this process behind.
        while parent is None or parent.is_alive():
            idle = self.on_change_only and not dirty
            connection.wait(waitables, timeout=1.0 if idle else max(0.0, due - time.monotonic()))
            changed = self.drain()
            if changed is None:
                return
            dirty = dirty or changed
            if (dirty or not self.on_change_only) and time.monotonic() >= due:
                start = time.monotonic()
                self.render()
                dirty = False
                due = start + self.period  # a slow frame is followed at once, with no catch-up burst

    def drain(self) -> bool | None:
        """Apply every waiting message, keeping only the newest state: changed?, or None to quit."""
        state = None
        changed = False
        while self.commands.poll():
            msg = self.commands.recv()
            self.ticket = max(self.ticket, msg.ticket)
            changed = True
            if isinstance(msg, Shutdown):
                return None
            if isinstance(msg, SetState):
                state = msg.state
            elif isinstance(msg, SetCamera):
                self.view = msg.view
            elif isinstance(msg, Resize):
                try:
                    new = FrameRing.attach(msg.ring_name)
                except FileNotFoundError:
                    continue  # the parent resized again before we got here; a newer Resize follows
                self.ring.close()
                self.ring = new
        if state is not None:
            self.world.apply_state(state)
        return changed

    def render(self) -> None:
        start = time.perf_counter()
        rgba = _draw(self.world.cid, self.renderer, self.ring, self.view)
        self.times.append((time.perf_counter() - start) * 1000)
        self.frames += 1
        self.ring.publish(rgba, self.ticket, self.frames)
        now = time.monotonic()
        self.stamps.append(now)
        recent = sum(1 for t in self.stamps if now - t <= 1.0)
        times = np.fromiter(self.times, float)
        self.ring.publish_stats(self.frames, float(times.mean()), float(np.percentile(times, 99)),
                                recent, self.times[-1], now)
