"""What the app remembers between sessions: the last profile, the window's layout and view.

A small JSON file in the user's config folder. A missing or corrupt file gives the defaults
(and a corrupt one is kept aside as .corrupt, not overwritten unseen): settings must never stop
the app from opening.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from telesim_gui.core.paths import user_config_dir

FILE_NAME = "settings.json"
MAX_BYTES = 1_000_000  # a real one is ~2 kB (the window layout as base64): past this it is not ours
# The camera dock's specs (ui/camera_dock.py): kept as typed, checked when they are opened. A
# list this long, or a spec this long, is not one a person typed.
MAX_REMEMBERED_CAMERAS = 16
MAX_CAMERA_SPEC = 2000


@dataclass
class AppSettings:
    last_profile: str | None = None
    window_geometry: str = ""  # base64 from QMainWindow.saveGeometry(), opaque here
    window_state: str = ""  # base64 from QMainWindow.saveState()
    view: str = ""
    first_run_seen: bool = False  # the twin view's getting-started card was shown (ui/first_run_overlay.py)
    cameras: list[str] = field(default_factory=list)  # the camera dock's specs, in its order
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.cameras = camera_specs(self.cameras)

    @staticmethod
    def path() -> Path:
        return user_config_dir() / FILE_NAME

    @classmethod
    def load(cls) -> tuple[AppSettings, str | None]:
        """(settings, a message if the file could not be used)."""
        path = cls.path()
        if not path.exists():
            return cls(), None
        try:
            with path.open("rb") as fh:
                data = fh.read(MAX_BYTES + 1)
            if len(data) > MAX_BYTES:
                raise ValueError("it is over the 1 MB a settings file may be")
            raw = json.loads(data.decode("utf-8"))
            if not isinstance(raw, dict):
                raise ValueError("not a JSON object")
            # Keys this version does not know (an older one's device ports) are ignored, not fatal.
            known = {f.name for f in fields(cls)}
            return cls(**{k: v for k, v in raw.items() if k in known}), None
        except (OSError, ValueError, TypeError, RecursionError) as exc:  # deep nesting: RecursionError
            aside = path.with_suffix(".json.corrupt")
            try:
                os.replace(path, aside)
            except OSError:
                aside = path
            return cls(), f"{path}: settings could not be read ({exc}); using defaults (old file kept as {aside.name})"

    def save(self) -> None:
        path = self.path()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(asdict(self), indent=2), encoding="utf-8")
        os.replace(tmp, path)  # atomic: a crash mid-write never leaves half a file


def camera_specs(value) -> list[str]:
    """The camera specs a settings file holds, as a list of distinct non-empty strings: anything
    else there (a file edited by hand, another version's) is left out, not fatal."""
    if not isinstance(value, list | tuple):
        return []
    specs: list[str] = []
    for item in value[:MAX_REMEMBERED_CAMERAS]:
        if isinstance(item, str) and item.strip() and len(item) <= MAX_CAMERA_SPEC and item.strip() not in specs:
            specs.append(item.strip())
    return specs
