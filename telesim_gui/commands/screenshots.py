"""`telesim-gui screenshots DIR [--size WxH] [--scene NAME …]`: the README's pictures, taken by
the app itself (telesim_gui/ui/screenshots/) on whatever display it is given — `make screenshot`
gives it Xvfb at a laptop's and a desktop's screen size."""

from __future__ import annotations

import re
from pathlib import Path

from telesim_gui.commands.common import bad

SIZE = re.compile(r"\s*(\d{1,5})\s*[xX×]\s*(\d{1,5})\s*")
LARGEST = 8192  # past a 8K screen a size is a typo, and its picture would not fit in memory well


def parse_size(text: str | None) -> tuple[int, int] | str | None:
    """(width, height), None for none given, or the one line saying what is wrong."""
    if text is None:
        return None
    found = SIZE.fullmatch(text)
    if found is None:
        return f"--size: '{text}' is not WIDTHxHEIGHT in pixels (e.g. 1366x768)"
    w, h = int(found[1]), int(found[2])
    if not (0 < w <= LARGEST and 0 < h <= LARGEST):
        return f"--size: {w}x{h} is outside 1x1 … {LARGEST}x{LARGEST}"
    return w, h


def out_folder_problem(out: Path) -> str | None:
    """Why the pictures cannot be written into `out` (created if missing), or None."""
    if out.exists() and not out.is_dir():
        return f"{out}: is a file, not a folder for the screenshots"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"{out}: cannot be created ({exc.strerror})"
    return None


def screenshots(args) -> int:
    from telesim_gui.commands.window import display_problem

    size = parse_size(args.size)
    problems = [p for p in (size if isinstance(size, str) else None, display_problem()) if p]
    # The folder is made only for a run that can take its pictures.
    problems = problems or [p for p in (out_folder_problem(args.out),) if p]
    if problems:
        return bad(problems)
    from telesim_gui.ui.screenshots.runner import SCENES, run_scenes

    scenes = args.scenes or list(SCENES)
    unknown = [name for name in scenes if name not in SCENES]
    if unknown:
        return bad([f"--scene: no scene '{name}' (scenes: {', '.join(SCENES)})" for name in unknown])
    return run_scenes(args.out, list(dict.fromkeys(scenes)), size, renderer=args.renderer)  # type: ignore[arg-type]
