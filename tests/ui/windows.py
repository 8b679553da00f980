"""The main window a test module shares (each one costs seconds to start and stop), made in user
folders of its own: its settings, caches and studies never touch another test's."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from telesim_gui.ui.main_window import MainWindow


@contextmanager
def window_in_own_folders(tmp_path_factory, **kwargs) -> Iterator[tuple[MainWindow, Path]]:
    """(the window on ur3_t42, the base of its config/cache/data folders); closed after."""
    base = tmp_path_factory.mktemp("window-user")
    with pytest.MonkeyPatch.context() as env:
        for name in ("CONFIG", "CACHE", "DATA"):
            env.setenv(f"TELESIM_{name}_DIR", str(base / name.lower()))
        win = MainWindow(robot="ur3_t42", remember=False, **kwargs)
        try:
            yield win, base
        finally:
            win.close()
