"""The renderer process a window's twin is drawn by: started for the twin's profile, fed its
session's state, and stopped with the session. The main window, the replay window and bench-gui
share this so each one draws a profile the same way and lets it go the same way."""

from __future__ import annotations

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.twin.session import TwinSession
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui.twin_view import TwinView


def renderer_ref(loaded: LoadedProfile) -> str:
    """How a renderer process names the profile: the file it was loaded from, else its name
    (the process loads the profile itself, so a built-in one is named, not handed over)."""
    return str(loaded.path) if loaded.origin == "file" else loaded.label


def start_renderer(session: TwinSession, view: TwinView, size: tuple[int, int], **options) -> RendererProcess:
    """A started renderer process for `session`'s profile, fed its state, drawn in `view`.
    `options`: RendererProcess's (prefer, max_fps, on_change_only)."""
    renderer = RendererProcess(renderer_ref(session.loaded), *size, **options)
    renderer.start()
    session.state_changed.connect(renderer.set_state)
    view.attach(renderer)
    return renderer


def close_twin(renderer: RendererProcess | None, session: TwinSession | None) -> None:
    """The window lets its twin go: the renderer process first (it draws the session's state),
    then the session. Either may be None (never started, or let go already)."""
    if renderer is not None:
        renderer.stop()
    if session is not None:
        session.close()
