"""A study folder removed under an open journal: save what the open connection still holds.

On Linux and macOS, deleting (or unmounting with `umount -l`) a folder whose journal is open
does not stop SQLite: its writes go on succeeding into a file no path leads to any more, and
vanish when the app closes. So before each transaction the journal checks that its file is
still the one at its path (same device and inode); when it is not, everything committed so far
is copied out of the open connection (SQLite's online backup) to where the journal was, or, if
something else stands there now or the place cannot be written, to the user's data folder.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
from datetime import datetime
from pathlib import Path

from telesim_gui.core import paths

RESCUED_DIR = "rescued"


def identity(path: Path) -> tuple[int, int] | None:
    """The file at `path` (device, inode), or None if nothing is there."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


def places(path: Path) -> list[Path]:
    """Where to save a removed journal, best first: where it was (if that is free again), then
    the user's data folder under a name that says which study it was and when."""
    stamp = datetime.now().strftime("%Y%m%dT%H%M%S")
    elsewhere = paths.user_studies_dir().parent / RESCUED_DIR / f"{path.parent.name}-{stamp}" / path.name
    return ([path] if not path.exists() else []) + [elsewhere]


def save_copy(conn: sqlite3.Connection, path: Path) -> Path | None:
    """Copy everything `conn` has committed into a new journal file; where it went, or None."""
    for target in places(path):
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            copy = sqlite3.connect(target)
            try:
                conn.backup(copy)
            finally:
                copy.close()
            return target
        except (OSError, sqlite3.Error):
            with contextlib.suppress(OSError):  # half a copy is not a journal: try the next place
                target.unlink(missing_ok=True)
    return None
