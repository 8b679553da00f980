"""Run the screenshot scenes, one after another, in user folders of their own.

The folders (config, cache, data) are a temporary directory set through the TELESIM_*_DIR
overrides before any window exists, so a picture never shows the user's remembered layout,
profiles or studies, and nothing of a scene (settings, journals, recordings) is written into
the user's folders. The scenes run in this process; their renderer and pipeline processes
inherit the overrides.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from telesim_gui.ui.event_loop import application
from telesim_gui.ui.screenshots import limits_scene, main_scene, replay_scene, study_scene
from telesim_gui.ui.screenshots.scene_kit import SceneFailed

EXIT_OK, EXIT_FAILURE = 0, 1
FOLDERS = ("CONFIG", "CACHE", "DATA")

Scene = Callable[[Path, tuple[int, int], Path, str], list[Path]]
# name -> the scene: (out_dir, size, work folder, renderer) -> the PNGs written. The default
# run is every scene; the README's pictures are named in each scene's module.
SCENES: dict[str, Scene] = {"main": main_scene.shoot, "study": study_scene.shoot, "replay": replay_scene.shoot,
                            "baxter": main_scene.shoot_baxter, "limits": limits_scene.shoot}


@contextmanager
def own_folders() -> Iterator[Path]:
    """A temporary base for the app's config, cache and data folders, removed afterwards."""
    saved = {name: os.environ.get(f"TELESIM_{name}_DIR") for name in FOLDERS}
    with tempfile.TemporaryDirectory(prefix="telesim-screenshots-") as base:
        try:
            for name in FOLDERS:
                os.environ[f"TELESIM_{name}_DIR"] = str(Path(base) / name.lower())
            yield Path(base)
        finally:
            for name, value in saved.items():
                if value is None:
                    os.environ.pop(f"TELESIM_{name}_DIR", None)
                else:
                    os.environ[f"TELESIM_{name}_DIR"] = value


def screen_size() -> tuple[int, int]:
    """The free area of the primary screen (the display the runner was given)."""
    screen = application().primaryScreen()
    area = screen.availableGeometry()
    return area.width(), area.height()


def run_scenes(out_dir: Path, scenes: list[str], size: tuple[int, int] | None = None,
               renderer: str = "auto") -> int:
    """Each scene's PNGs into `out_dir` at `size` (default: the screen's); a scene that fails is
    one line on stderr, the others still run. 0 if every scene wrote its pictures, else 1."""
    application().setDesktopFileName("telesim-gui")
    size = size or screen_size()
    code = EXIT_OK
    with own_folders() as base:
        for name in scenes:
            work = base / f"scene-{name}"
            work.mkdir()
            try:
                written = SCENES[name](out_dir, size, work, renderer)
            except SceneFailed as exc:
                print(f"screenshots: {name}: {exc}", file=sys.stderr)
                code = EXIT_FAILURE
                continue
            for path in written:
                print(f"wrote {path}")
    return code
