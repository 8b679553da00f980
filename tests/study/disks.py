"""Real disk faults for the study's tests: a folder on a small tmpfs that fills up, and a
read-only view of a folder, each a real filesystem the kernel enforces (no mock of SQLite or
of the OS), so the journal meets exactly the errors a lab PC would give it.

Mounting needs root (CAP_SYS_ADMIN), which this project's sandbox and CI containers have. As
another user, a folder chmod'ed 0o555 is just as real a refusal (EACCES instead of EROFS): the
kernel applies permissions to everyone but root, which is why chmod is not used as root. A full
disk has no such stand-in without root, so those tests skip, saying why.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest


@cache
def can_mount() -> bool:
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    probe = Path(f"/tmp/telesim-mount-probe-{os.getpid()}")
    probe.mkdir(exist_ok=True)
    try:
        ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(probe)],
                            capture_output=True).returncode == 0
        if ok:
            subprocess.run(["umount", str(probe)], check=True)
        return ok
    finally:
        probe.rmdir()


def need_mount() -> None:
    if not can_mount():
        pytest.skip("needs root with mount (a size-limited tmpfs is the real full disk); not available here")


def _unmount(folder: Path) -> None:
    # Lazy: a test that failed half-way may still hold a file open there; the folder goes anyway.
    subprocess.run(["umount", "-l", str(folder)], check=False, capture_output=True)


@contextlib.contextmanager
def small_disk(folder: Path, kib: int = 300) -> Iterator[Path]:
    """`folder` as a tmpfs of `kib` KiB: writes beyond it fail with ENOSPC / SQLITE_FULL."""
    need_mount()
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs", str(folder)], check=True)
    try:
        yield folder
    finally:
        _unmount(folder)


def fill(folder: Path, name: str = "filler") -> Path:
    """Take every free byte of the disk under `folder` (a file to delete to free them again)."""
    filler = folder / name
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    try:
        with contextlib.suppress(OSError):  # unbuffered: ENOSPC ends the loop, not a later close()
            while os.write(fd, b"\0" * 4096):
                pass
    finally:
        os.close(fd)
    return filler


@contextlib.contextmanager
def read_only_view(source: Path, view: Path) -> Iterator[Path]:
    """`source` seen read-only at `view`: as root a read-only bind mount (EROFS for everyone),
    as another user the same folder with its write permission taken away (EACCES)."""
    if os.geteuid() != 0:
        modes = {p: p.stat().st_mode for p in [source, *source.rglob("*")] if p.is_dir()}
        for p in modes:
            p.chmod(0o555)
        try:
            yield source
        finally:
            for p, mode in modes.items():
                p.chmod(mode)
        return
    need_mount()
    view.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "--bind", str(source), str(view)], check=True)
    try:
        subprocess.run(["mount", "-o", "remount,bind,ro", str(view)], check=True)
        yield view
    finally:
        _unmount(view)
