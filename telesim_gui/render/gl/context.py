"""The OpenGL context the twin is drawn with: moderngl, headless, over EGL.

EGL needs no window or X server, so the renderer process draws the same way on a lab PC, a
CI runner and a GPU-less VM (Mesa's llvmpipe rasterises on the CPU there).
"""

from __future__ import annotations

import re

GL_VERSION = 330  # the shaders' #version; llvmpipe offers 4.5


def create_context():
    import moderngl

    return moderngl.create_standalone_context(backend="egl", require=GL_VERSION)


def gl_name(vendor: str, renderer: str) -> str:
    """'Mesa llvmpipe' from GL_VENDOR 'Mesa' and GL_RENDERER 'llvmpipe (LLVM 15.0.6, 256 bits)'."""
    name = re.split(r" \(|/", renderer.strip())[0] or "unknown GPU"
    maker = re.split(r"[ /]", vendor.strip())[0]
    return f"{maker} {name}" if maker and maker.lower() not in name.lower() else name
