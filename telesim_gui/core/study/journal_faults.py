"""When the disk under a study fails: one sentence naming the folder and what to do.

A study folder can fill up, be (or become) read-only, be missing, or be removed while the app
has its journal open. SQLite and the OS report these as codes ("database or disk is full",
"unable to open database file", errno 28 …) that say neither which folder nor what to do;
here each becomes a StudyDiskFault whose `str()` is one line for the person at the lab PC.

StudyDiskFault is a JournalUnreadable (so a ValueError): every caller that already says a bad
journal in one line (the window's study box, `export`, the autopilot) says these the same way.
"""

from __future__ import annotations

import errno
import os
import sqlite3
from pathlib import Path

from telesim_gui.core.config.problems import display_path
from telesim_gui.core.study.journal_schema import JournalUnreadable

FULL, READ_ONLY, MISSING, REMOVED, FAILED = "full", "read-only", "missing", "removed", "failed"

_FULL_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
_READ_ONLY_ERRNOS = {errno.EROFS, errno.EACCES, errno.EPERM}
_MISSING_ERRNOS = {errno.ENOENT, errno.ENOTDIR, errno.ENODEV, errno.ENXIO}
# SQLite's primary result codes (the low byte of sqlite_errorcode).
_SQLITE_READONLY, _SQLITE_FULL = 8, 13
_SQLITE_BUSY_OR_LOCKED = (5, 6)


class StudyDiskFault(JournalUnreadable):
    """The study folder failed under a write. `kind` is FULL, READ_ONLY, MISSING, REMOVED or
    FAILED; `folder` the folder named; `str()` one line: the folder, what happened, what to do."""

    def __init__(self, folder: Path | str, kind: str, sentence: str):
        self.folder, self.kind = Path(folder), kind
        self.path = self.folder
        ValueError.__init__(self, f"{display_path(folder)}: {sentence}")


ANOTHER_STUDY = "choose another study folder"
ANOTHER_EXPORT = "export to another folder"


def _said(what: str, todo: str, kept: str) -> str:
    return f"{what}; {todo}" + (f" ({kept})" if kept else "")


def full(folder: Path, kept: str = "", instead: str = ANOTHER_STUDY) -> StudyDiskFault:
    return StudyDiskFault(folder, FULL, _said("the disk is full", f"free some space on it, or {instead}", kept))


def read_only(folder: Path, kept: str = "", instead: str = ANOTHER_STUDY) -> StudyDiskFault:
    return StudyDiskFault(folder, READ_ONLY, _said("the folder cannot be written (read-only)",
                                                   f"make it writable, or {instead}", kept))


def missing(folder: Path, reason: str, kept: str = "", instead: str = ANOTHER_STUDY) -> StudyDiskFault:
    return StudyDiskFault(folder, MISSING, _said(f"the folder is not there and cannot be made ({reason})",
                                                 f"check the path or plug in the drive it is on, or {instead}",
                                                 kept))


def removed(folder: Path, rescued: Path | None) -> StudyDiskFault:
    if rescued is None:
        where = ("its journal could not be saved anywhere else: keep the app open, make room on a drive "
                 "and try again")
    else:
        where = (f"its journal as it stood (everything logged until now) was written back to "
                 f"{display_path(rescued)}; the last action was not logged, do it again")
    return StudyDiskFault(folder, REMOVED, f"the study folder was removed while the study was open; {where}")


def failed(folder: Path, reason: str, kept: str = "", instead: str = ANOTHER_STUDY) -> StudyDiskFault:
    return StudyDiskFault(folder, FAILED, _said(f"the disk failed ({reason})",
                                                f"check the drive and its cable, or {instead}", kept))


def kept_in(journal: Path) -> str:
    """The reassurance a fault during a session gives: what was logged is safe, and where."""
    return f"everything logged before this is kept in {display_path(journal)}"


def folder_state(folder: Path) -> str | None:
    """What is wrong with `folder` as far as the OS tells: MISSING, READ_ONLY, FULL or None.
    Asked when SQLite's code is vague ("unable to open database file", "disk I/O error")."""
    if not folder.is_dir():
        return MISSING
    if not os.access(folder, os.W_OK):  # also true for root on a read-only mount (EROFS)
        return READ_ONLY
    try:
        st = os.statvfs(folder)
    except OSError:
        return None
    free = st.f_bfree if os.geteuid() == 0 else st.f_bavail
    return FULL if free == 0 else None


def _by_kind(kind: str | None, folder: Path, reason: str, kept: str, instead: str) -> StudyDiskFault:
    if kind == FULL:
        return full(folder, kept, instead)
    if kind == READ_ONLY:
        return read_only(folder, kept, instead)
    if kind == MISSING:
        return missing(folder, reason, kept, instead)
    return failed(folder, reason, kept, instead)


def from_sqlite(exc: sqlite3.Error, folder: Path, kept: str = "") -> StudyDiskFault:
    """The fault behind an error SQLite raised while using the journal in `folder`."""
    code = (getattr(exc, "sqlite_errorcode", 0) or 0) & 0xFF
    if code == _SQLITE_FULL:
        return full(folder, kept)
    if code == _SQLITE_READONLY:
        return read_only(folder, kept)
    return _by_kind(folder_state(folder), folder, str(exc), kept, ANOTHER_STUDY)


def from_os_error(exc: OSError, folder: Path, kept: str = "", instead: str = ANOTHER_STUDY) -> StudyDiskFault:
    """The fault behind an OSError met while writing into `folder`; `instead`: the way round it."""
    if exc.errno in _FULL_ERRNOS:
        kind: str | None = FULL
    elif exc.errno in _READ_ONLY_ERRNOS:
        kind = READ_ONLY
    elif exc.errno in _MISSING_ERRNOS:
        kind = MISSING
    else:
        kind = folder_state(folder)
    return _by_kind(kind, folder, exc.strerror or str(exc), kept, instead)


def is_disk_error(exc: BaseException) -> bool:
    """An SQLite error from the disk under a journal in use (full, read-only, gone, failing, or
    the file damaged under it), not from a mistake in the code (IntegrityError, …) nor another
    program holding the journal (busy, locked), which no advice about the disk would fix."""
    if not (isinstance(exc, sqlite3.OperationalError) or type(exc) is sqlite3.DatabaseError):
        return False
    return ((getattr(exc, "sqlite_errorcode", 0) or 0) & 0xFF) not in _SQLITE_BUSY_OR_LOCKED
