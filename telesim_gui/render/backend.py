"""Which renderer draws: the EGL plugin when it loads, else PyBullet's TinyRenderer.

Runs in the renderer process only. The EGL plugin has two traps handled here: it exits the
whole process when no EGL display can be opened, and it silently leaves out every body created
before it was loaded.
"""

from __future__ import annotations

import importlib.util
import os
import re
import signal
import time

from telesim_gui.core.twin.bullet import CapturedOutput, p


def _short_gl_name(log: str) -> str:
    """'EGL (Mesa llvmpipe)' from the plugin's GL_VENDOR / GL_RENDERER lines."""
    vendor = re.search(r"GL_VENDOR=(.*)", log)
    renderer = re.search(r"GL_RENDERER=(.*)", log)
    if not renderer:
        return "EGL"
    name = re.split(r" \(|/", renderer.group(1).strip())[0]
    maker = re.split(r"[ /]", vendor.group(1).strip())[0] if vendor else ""
    return f"EGL ({maker} {name})" if maker and maker.lower() not in name.lower() else f"EGL ({name})"


def _probe_egl(path: str) -> str | None:
    """None if the EGL plugin loads, else why not.

    The plugin calls exit(1) when it finds no usable EGL ("failed to EGL with glad."), which
    would take this process with it, so it is tried first in a forked copy of this process.
    Where there is no fork (Windows has no EGL plugin anyway) it is simply loaded.
    """
    if not hasattr(os, "fork"):
        return None
    with CapturedOutput() as out:
        pid = os.fork()
        if pid == 0:  # the probe: nothing here may return or raise into the caller's code
            code = 4
            try:
                cid = p.connect(p.DIRECT)
                code = 0 if p.loadPlugin(path, "_eglRendererPlugin", physicsClientId=cid) >= 0 else 3
            finally:
                os._exit(code)
        deadline = time.monotonic() + 15.0
        while (status := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        if status[0] == 0:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "EGL initialisation did not finish within 15 s"
    code = os.waitstatus_to_exitcode(status[1])
    if code == 0:
        return None
    said = [line.strip() for line in out.text.splitlines()
            if line.strip() and not line.startswith(("pybullet build time", "EGL device choice"))]
    return said[-1] if said else f"the plugin gave up (exit code {code})"


def build_world(profile, urdf_path, prefer: str):
    """(TwinWorld, pybullet renderer, "egl"|"tiny", detail). RuntimeError if "egl" was required."""
    from telesim_gui.core.twin.world import TwinWorld

    world = why = None
    if prefer != "tiny":
        spec = importlib.util.find_spec("eglRenderer")
        why = _probe_egl(spec.origin) if spec and spec.origin else "the eglRenderer module is not installed"
        if why is None:
            loaded = {"plugin": -1, "banner": ""}

            def load_plugin(cid: int) -> None:
                with CapturedOutput() as out:
                    loaded["plugin"] = p.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=cid)
                loaded["banner"] = out.text

            with CapturedOutput():  # URDF warnings
                world = TwinWorld(profile, urdf_path, decor=True, on_connect=load_plugin)
            if loaded["plugin"] >= 0:
                return world, p.ER_BULLET_HARDWARE_OPENGL, "egl", _short_gl_name(loaded["banner"])
            why = "loadPlugin refused it"
        if prefer == "egl":
            if world is not None:
                world.close()
            raise RuntimeError(f"EGL renderer unavailable: {why}")
    if world is None:
        with CapturedOutput():
            world = TwinWorld(profile, urdf_path, decor=True)
    detail = "TinyRenderer (requested)" if why is None else f"TinyRenderer (EGL plugin did not load: {why})"
    return world, p.ER_TINY_RENDERER, "tiny", detail
