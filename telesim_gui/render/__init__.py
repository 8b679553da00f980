"""Drawing the twin outside the GUI's interpreter (no Qt here).

PyBullet holds the GIL for the whole of every call, so frames are drawn in a spawned process
that mirrors the twin's state and writes them into shared memory (see process.RendererProcess).
"""

from telesim_gui.render.camera import PRESETS, CameraView, preset, presets
from telesim_gui.render.process import RendererProcess

__all__ = ["PRESETS", "CameraView", "RendererProcess", "preset", "presets"]
