"""The renderer process: its messages and its main loop (runs in a spawned child, no Qt).

It builds its own copy of the twin from the profile, mirrors the state the parent sends and
draws frames into the shared ring as fast as it may (capped), never waiting for a reader.
Every message carries a ticket (increasing); each frame records the newest ticket applied
before it was drawn, so the parent can tell when a frame shows what it asked for.

A second, smaller view can be drawn by the same process into a ring of its own, every
`every`-th frame of the main view: one copy of the scene and one GL context serve both, where a
second process would load the robot's meshes again and compete for the same two cores.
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
from telesim_gui.render.overlays import Markers, Overlays
from telesim_gui.render.scene_overlays import SceneOverlays

MAIN, SECOND = "main", "second"

RENDER_NICENESS = 15
STATS_EVERY = 8
# Rasteriser threads beside a real-time loop, and beside an ordinary one (measured on Baxter's
# 42k triangles, 640×480: 21.7 ms a frame with one thread, 16.5 ms with two).
LLVMPIPE_THREADS_BESIDE_RT, LLVMPIPE_THREADS = 2, 1


def llvmpipe_threads() -> int:
    from telesim_gui.core.motion import realtime

    return LLVMPIPE_THREADS_BESIDE_RT if realtime.permitted() else LLVMPIPE_THREADS


@dataclass
class SetState:
    state: TwinState
    ticket: int = 0


@dataclass
class SetCamera:
    view: CameraView
    ticket: int = 0
    which: str = MAIN  # or SECOND


@dataclass
class SetOverlays:
    overlays: Overlays
    ticket: int = 0


@dataclass
class SetMarkers:
    markers: Markers
    ticket: int = 0


@dataclass
class SetSecondView:
    ring_name: str | None  # None: stop drawing the second view
    every: int = 2  # draw it on every n-th frame of the main view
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
    renderer: str  # "gl" | "egl" | "tiny"
    detail: str
    view: CameraView | None = None  # the camera it starts with (the profile's default preset)


@dataclass
class Failed:  # child -> parent, one line for people; the child exits after sending it
    message: str


def _draw(cid: int, renderer, ring: FrameRing, view: CameraView) -> np.ndarray:
    """renderer: a PyBullet renderer for getCameraImage (an int), or the twin's own GLScene."""
    w, h = ring.width, ring.height
    if not isinstance(renderer, int):  # GLScene, not imported here: the GUI imports this module
        return renderer.render(view.view_matrix(), view.projection_matrix(w / h), w, h)
    _, _, rgba, _, _ = p.getCameraImage(
        w, h, view.view_matrix(), view.projection_matrix(w / h), renderer=renderer,
        flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=cid)
    return np.asarray(rgba, np.uint8).reshape(h, w, 4)


def main(ref: str, ring_name: str, prefer: str, max_fps: float, on_change_only: bool,
         commands: connection.Connection, reports: connection.Connection) -> None:
    """The child's entry point. Reports Ready or Failed, never a traceback."""
    world = ring = None
    # Drawing is best effort; the pipeline's 2 ms cycle and the window's event loop are not. On a
    # 2-core PC the scheduler should take the renderer's time first (a frame late, not a cycle).
    with contextlib.suppress(OSError, AttributeError):  # no nice() on Windows
        os.nice(RENDER_NICENESS)
    # Mesa's software rasteriser spreads a frame over every core by default. On 2 cores that
    # takes the pipeline's core too, unless its loop runs at real-time priority, which no
    # ordinary thread can preempt; this account may promote a thread exactly when the pipeline's
    # process (the same account) may. Must be set before Mesa loads.
    os.environ.setdefault("LP_NUM_THREADS", str(llvmpipe_threads()))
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
        overlays = SceneOverlays(world, loaded.urdf_path, translucent=kind in ("gl", "egl"))
        view = preset(loaded.profile, aspect=ring.width / ring.height)
        _Loop(world, overlays, ring, renderer, view, max_fps, on_change_only, commands, reports).run(kind, detail)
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


class _Timing:
    """Draw times and publish times of one view, for the stats its ring carries."""

    def __init__(self):
        self.frames = 0
        self.times: deque[float] = deque(maxlen=240)  # render ms, for mean / p99
        self.stamps: deque[float] = deque()  # when each frame of the last second was published, for fps
        self.mean_ms = self.p99_ms = 0.0

    def publish(self, ring: FrameRing, rgba: np.ndarray, ticket: int, ms: float) -> None:
        self.times.append(ms)
        self.frames += 1
        ring.publish(rgba, ticket, self.frames)
        now = time.monotonic()
        self.stamps.append(now)
        while now - self.stamps[0] > 1.0:
            self.stamps.popleft()
        # The mean and p99 of 240 draws, every STATS_EVERY frames: a percentile each frame
        # was 2 % of the renderer's time, which the window's frame rate pays for.
        if (self.frames - 1) % STATS_EVERY == 0:
            times = np.fromiter(self.times, float)
            self.mean_ms, self.p99_ms = float(times.mean()), float(np.percentile(times, 99))
        ring.publish_stats(self.frames, self.mean_ms, self.p99_ms, len(self.stamps), ms, now)


class _SecondView:
    def __init__(self, ring: FrameRing, every: int):
        self.ring, self.every = ring, max(1, int(every))
        self.drawn_ticket = -1  # the ticket its newest frame shows; -1: none drawn yet


class _Loop:
    def __init__(self, world, overlays, ring, renderer, view, max_fps, on_change_only, commands, reports):
        self.world, self.overlays, self.ring, self.renderer = world, overlays, ring, renderer
        self.views = {MAIN: view, SECOND: view}  # the second view starts as a copy of the main one
        self.period = 1.0 / max_fps
        self.on_change_only = on_change_only
        self.commands, self.reports = commands, reports
        self.ticket = 0
        self.main_timing, self.second_timing = _Timing(), _Timing()
        self.second: _SecondView | None = None

    def run(self, kind: str, detail: str) -> None:
        parent = parent_process()
        waitables = [self.commands] + ([parent.sentinel] if parent is not None else [])
        # The window asks for its view's size while the world is being built: the first picture
        # is drawn at that size, not at the starting one (and is not replaced a moment later).
        if self.drain() is None:
            return
        self.render()
        self.reports.send(Ready(kind, detail, self.views[MAIN]))
        due = time.monotonic() + self.period
        dirty = False
        # Checking the parent every turn means a killed app never leaves this process behind.
        while parent is None or parent.is_alive():
            idle = self.on_change_only and not dirty and not self.second_behind()
            connection.wait(waitables, timeout=1.0 if idle else max(0.0, due - time.monotonic()))
            changed = self.drain()
            if changed is None:
                return
            dirty = dirty or changed
            if time.monotonic() < due:
                continue
            start = time.monotonic()
            if dirty or not self.on_change_only:
                self.render()
                dirty = False
            elif self.second_behind():
                # Only when drawing on change: the last change fell on a frame that skipped the
                # second view, and no further frame is coming to catch it up.
                self.render_second()
            else:
                continue
            due = start + self.period  # a slow frame is followed at once, with no catch-up burst

    def second_behind(self) -> bool:
        return self.second is not None and self.second.drawn_ticket < self.ticket

    def drain(self) -> bool | None:
        """Apply every waiting message, keeping only the newest state: changed?, or None to quit."""
        state = overlays = markers = None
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
                self.views[msg.which] = msg.view
            elif isinstance(msg, SetOverlays):
                overlays = msg.overlays
            elif isinstance(msg, SetMarkers):
                markers = msg.markers
            elif isinstance(msg, Resize):
                self.ring = self._swap(self.ring, msg.ring_name) or self.ring
            elif isinstance(msg, SetSecondView):
                self._set_second(msg)
        if state is not None:
            self.world.apply_state(state)
        if overlays is not None:
            self.overlays.set_overlays(overlays)
        if markers is not None:
            self.overlays.set_markers(markers)
        return changed

    @staticmethod
    def _swap(old: FrameRing | None, name: str) -> FrameRing | None:
        """The ring of this name in place of `old`; None if the parent already dropped it."""
        try:
            new = FrameRing.attach(name)
        except FileNotFoundError:
            return None  # the parent moved on before we got here; a newer message follows
        if old is not None:
            old.close()
        return new

    def _set_second(self, msg: SetSecondView) -> None:
        old = self.second.ring if self.second is not None else None
        if msg.ring_name is None:
            if old is not None:
                old.close()
            self.second = None
            return
        ring = self._swap(old, msg.ring_name)
        if ring is not None:
            self.second = _SecondView(ring, msg.every)

    def render(self) -> None:
        start = time.perf_counter()
        rgba = _draw(self.world.cid, self.renderer, self.ring, self.views[MAIN])
        self.main_timing.publish(self.ring, rgba, self.ticket, (time.perf_counter() - start) * 1000)
        if self.second is not None and self.main_timing.frames % self.second.every == 0:
            self.render_second()

    def render_second(self) -> None:
        start = time.perf_counter()
        rgba = _draw(self.world.cid, self.renderer, self.second.ring, self.views[SECOND])
        self.second_timing.publish(self.second.ring, rgba, self.ticket, (time.perf_counter() - start) * 1000)
        self.second.drawn_ticket = self.ticket
