"""The safety limits dialog on the default profile, at the size it opens at (its own screenshot
helper, ui/dialogs/limits_dialog.py), in the runner's folders: a user's edited copy of the
profile is not what the README shows."""

from __future__ import annotations

from pathlib import Path

from telesim_gui.core.config.registry import DEFAULT_PROFILE
from telesim_gui.ui.dialogs import limits_dialog
from telesim_gui.ui.screenshots.scene_kit import SceneFailed


def shoot(out_dir: Path, size: tuple[int, int], work: Path, renderer: str = "auto") -> list[Path]:
    try:
        return [limits_dialog.screenshot(out_dir / "limits-dialog.png", DEFAULT_PROFILE)]
    except OSError as exc:
        raise SceneFailed(str(exc)) from exc
