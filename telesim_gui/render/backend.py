"""Which renderer draws: the twin's own OpenGL renderer, else PyBullet's EGL plugin, else TinyRenderer.

Runs in the renderer process only. On this project's 2-core llvmpipe machine at 640x480 (medians
of 25 frames, six runs beside other work) the OpenGL renderer (render/gl) draws UR3 and Baxter
in 9-17 and 13-23 ms; the EGL plugin, which always renders a 4096² shadow map, in 39-73 and
150-295 ms; TinyRenderer in 66-88 and 180-330 ms.

Both EGL paths are probed in a forked copy of this process first: the plugin exits the whole
process when no EGL display can be opened, and a broken EGL driver may crash in C. The plugin
also silently leaves out every body created before it was loaded.
"""

from __future__ import annotations

import importlib.util
import os
import re
import signal
import sys
import time
from collections.abc import Callable

from telesim_gui.core.twin.bullet import CapturedOutput, p

PROBE_TIMEOUT = 15.0  # s: llvmpipe's first context takes well under one


def _short_gl_name(log: str) -> str:
    """'EGL (Mesa llvmpipe)' from the plugin's GL_VENDOR / GL_RENDERER lines."""
    from telesim_gui.render.gl.context import gl_name

    vendor = re.search(r"GL_VENDOR=(.*)", log)
    renderer = re.search(r"GL_RENDERER=(.*)", log)
    if not renderer:
        return "EGL"
    return f"EGL ({gl_name(vendor.group(1) if vendor else '', renderer.group(1))})"


def _in_fork(attempt: Callable[[], bool]) -> str | None:
    """None if attempt() returns True in a forked copy of this process, else why not.

    Where there is no fork (Windows has no EGL anyway) the caller simply tries for real.
    """
    if not hasattr(os, "fork"):
        return None
    with CapturedOutput() as out:
        pid = os.fork()
        if pid == 0:  # the probe: nothing here may return or raise into the caller's code
            code = 4
            try:
                code = 0 if attempt() else 3
            except BaseException as exc:
                named = type(exc) is not Exception  # moderngl raises bare Exceptions
                print(f"{type(exc).__name__}: {exc}" if named else str(exc), file=sys.stderr, flush=True)
            finally:
                os._exit(code)
        deadline = time.monotonic() + PROBE_TIMEOUT
        while (status := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        if status[0] == 0:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return f"EGL initialisation did not finish within {PROBE_TIMEOUT:.0f} s"
    code = os.waitstatus_to_exitcode(status[1])
    if code == 0:
        return None
    said = [line.strip() for line in out.text.splitlines()
            if line.strip() and not line.startswith(("pybullet build time", "EGL device choice"))]
    return said[-1] if said else f"it gave up (exit code {code})"


def _probe_egl_plugin(path: str) -> str | None:
    def attempt() -> bool:
        cid = p.connect(p.DIRECT)
        return p.loadPlugin(path, "_eglRendererPlugin", physicsClientId=cid) >= 0

    return _in_fork(attempt)


def _probe_gl() -> str | None:
    if importlib.util.find_spec("moderngl") is None:
        return "moderngl is not installed"

    def attempt() -> bool:
        from telesim_gui.render.gl.context import create_context

        create_context().release()
        return True

    return _in_fork(attempt)


def _build_gl(profile, urdf_path):
    """(world, scene) drawn by the OpenGL renderer, or (None, why not)."""
    why = _probe_gl()
    if why is not None:
        return None, why
    import moderngl

    from telesim_gui.core.twin.world import TwinWorld
    from telesim_gui.render.gl.draw_model import drawing_urdf
    from telesim_gui.render.gl.meshes import MeshUnavailable
    from telesim_gui.render.gl.scene import GLScene

    world = None
    try:
        # The twin with its visual meshes as the decimated copies drawn: PyBullet would parse
        # and keep the full COLLADA files only to report their names (gl/draw_model.py).
        drawn = drawing_urdf(urdf_path, profile.view.triangle_budget)
        with CapturedOutput():  # URDF warnings
            world = TwinWorld(profile, drawn, decor=True, visuals=True)
        return world, GLScene(world.cid, budget=profile.view.triangle_budget)
    except MeshUnavailable as exc:
        why = str(exc)
    except moderngl.Error as exc:
        why = f"OpenGL error: {exc}"
    if world is not None:
        world.close()
    return None, why


def _build_egl_plugin(profile, urdf_path):
    """(world, detail) drawn by the EGL plugin, or (None, why not)."""
    from telesim_gui.core.twin.world import TwinWorld

    spec = importlib.util.find_spec("eglRenderer")
    if not spec or not spec.origin:
        return None, "the eglRenderer module is not installed"
    why = _probe_egl_plugin(spec.origin)
    if why is not None:
        return None, why
    loaded = {"plugin": -1, "banner": ""}

    def load_plugin(cid: int) -> None:
        with CapturedOutput() as out:
            loaded["plugin"] = p.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=cid)
        loaded["banner"] = out.text

    with CapturedOutput():
        world = TwinWorld(profile, urdf_path, decor=True, visuals=True, on_connect=load_plugin)
    if loaded["plugin"] >= 0:
        return world, _short_gl_name(loaded["banner"])
    world.close()
    return None, "loadPlugin refused it"


def build_world(profile, urdf_path, prefer: str):
    """(TwinWorld, renderer, kind, detail): kind "gl", "egl" or "tiny"; renderer the GLScene
    for "gl", else the PyBullet renderer to pass to getCameraImage; detail one line for people.

    prefer "auto" takes the first that works of gl, egl, tiny; "gl" and "egl" raise
    RuntimeError when that one does not work; "tiny" takes TinyRenderer.
    """
    from telesim_gui.core.twin.world import TwinWorld

    notes = []
    if prefer in ("auto", "gl"):
        world, got = _build_gl(profile, urdf_path)
        if world is not None:
            return world, got, "gl", got.describe()
        if prefer == "gl":
            raise RuntimeError(f"OpenGL renderer unavailable: {got}")
        notes.append(f"OpenGL renderer unavailable: {got}")
    if prefer in ("auto", "egl"):
        world, got = _build_egl_plugin(profile, urdf_path)
        if world is not None:
            return world, p.ER_BULLET_HARDWARE_OPENGL, "egl", "; ".join([got] + notes)
        if prefer == "egl":
            raise RuntimeError(f"EGL renderer unavailable: {got}")
        notes.append(f"EGL plugin did not load: {got}")
    with CapturedOutput():
        world = TwinWorld(profile, urdf_path, decor=True, visuals=True)
    detail = f"TinyRenderer ({'; '.join(notes)})" if notes else "TinyRenderer (requested)"
    return world, p.ER_TINY_RENDERER, "tiny", detail
