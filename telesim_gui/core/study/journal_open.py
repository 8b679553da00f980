"""Opening a journal file for the study (writing) or only to read it (export, analysis).

To write, the study folder must be there (it is made if new) and writable; when the disk says
no, the StudyDiskFault names the folder and what to do, never SQLite's "unable to open database
file".

To read, a study on read-only media (a DVD, a write-protected stick, a read-only share) must
still export: SQLite cannot open a WAL journal there the usual way, since it would make its
`-shm` file beside it. A journal with no pending WAL is opened `immutable=1`, which is exact
when nothing can change the file. One whose `-wal` still holds commits (the app stopped before
it folded them in) would read as if those were never made, so the two files are copied to a
private temporary folder and the copy is opened, its WAL replayed: every committed event reads.
"""

from __future__ import annotations

import os
import shutil
import sqlite3
import tempfile
from collections.abc import Callable
from pathlib import Path

from telesim_gui.core.study import journal_faults as faults
from telesim_gui.core.study.journal_schema import JournalUnreadable, connect


def for_writing(path: Path) -> sqlite3.Connection:
    """The journal at `path`, made (with its folder) if new; StudyDiskFault if the disk refuses."""
    folder = path.parent
    kept = "" if not path.exists() else "the journal in it is untouched"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # SQLite would open a journal it cannot write read-only without a word (when its -shm is
        # there) and refuse only the first event: say it now, before a participant is begun.
        if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
            raise faults.read_only(folder, kept)
        return connect(path)
    except sqlite3.OperationalError as exc:
        raise faults.from_sqlite(exc, folder, kept) from None
    except OSError as exc:
        raise faults.from_os_error(exc, folder, kept) from None


def for_reading(path: Path) -> tuple[sqlite3.Connection, Callable[[], None] | None]:
    """(a connection that refuses writes, what to call after closing it) for an existing
    journal, wherever it is; JournalUnreadable naming the file if it cannot be read."""
    wal = path.with_name(path.name + "-wal")
    try:
        if wal.is_file() and wal.stat().st_size > 0:
            return _pending_copy(path, wal)
        return connect(path, read_only=True, uri=path.resolve().as_uri() + "?immutable=1"), None
    except sqlite3.OperationalError as exc:
        raise JournalUnreadable(path, f"cannot be read ({exc})") from None
    except OSError as exc:
        raise JournalUnreadable(path, f"cannot be read ({exc.strerror or exc})") from None


def _pending_copy(path: Path, wal: Path) -> tuple[sqlite3.Connection, Callable[[], None]]:
    scratch = Path(tempfile.mkdtemp(prefix="telesim-journal-"))
    try:
        shutil.copyfile(path, scratch / path.name)
        shutil.copyfile(wal, scratch / wal.name)
        conn = connect(scratch / path.name, read_only=True, shown_as=path)
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    return conn, lambda: shutil.rmtree(scratch, ignore_errors=True)
