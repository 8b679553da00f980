"""One connection to a journal file, shared by the threads that log (the panel, the twin's
event detector) and grouped into transactions that commit whole or not at all.

A disk that fails under a transaction (full, read-only, gone) rolls it back and raises a
StudyDiskFault naming the study folder: the journal stays as it was after the last commit, and
the connection goes on working once the cause is gone (space freed, the folder writable again).
"""

from __future__ import annotations

import contextlib
import sqlite3
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from telesim_gui.core.study import journal_faults as faults
from telesim_gui.core.study.journal_faults import StudyDiskFault
from telesim_gui.core.study.journal_rescue import identity, save_copy
from telesim_gui.core.study.journal_schema import connect


class JournalConnection:
    def __init__(self, conn: sqlite3.Connection, path: Path, *, read_only: bool = False,
                 on_close: Callable[[], None] | None = None):
        """`read_only`: opened only to read (journal_open.for_reading); `on_close` runs after close."""
        self._conn = conn
        self._conn.row_factory = sqlite3.Row
        self.path = path
        self.read_only = read_only
        self.fault: StudyDiskFault | None = None  # the last transaction's fault; None once one commits
        self.fault_spells = 0  # how many times the disk went from working to failing: say each once
        self._on_close = on_close
        self._identity = None if read_only else identity(path)
        # Re-entrant: a transaction() block calls methods that open transaction() blocks of their own.
        self._lock = threading.RLock()
        self._depth = 0

    def close(self) -> None:
        with self._lock:
            self._conn.close()
            if self._on_close is not None:
                self._on_close()
                self._on_close = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def transaction(self) -> Iterator[None]:
        """Group calls into one commit; nested blocks join the outermost one, and an error that
        leaves the outermost block rolls all of it back (a disk's error as a StudyDiskFault)."""
        with self._lock:
            if self._depth:
                self._depth += 1
                try:
                    yield
                finally:
                    self._depth -= 1
                return
            self._check_in_place()
            self._depth = 1
            try:
                self._conn.execute("BEGIN IMMEDIATE")
                yield
                self._conn.execute("COMMIT")
            except BaseException as exc:
                self._roll_back()
                if faults.is_disk_error(exc):
                    raise self._fault(exc) from None
                raise
            finally:
                self._depth = 0
            self.fault = None

    def _roll_back(self) -> None:
        # SQLite may have rolled back already (a full disk can end the transaction itself).
        with contextlib.suppress(sqlite3.Error):
            if self._conn.in_transaction:
                self._conn.execute("ROLLBACK")

    def _fault(self, exc: sqlite3.Error) -> StudyDiskFault:
        return self._failing(faults.from_sqlite(exc, self.path.parent, faults.kept_in(self.path)))

    def _failing(self, fault: StudyDiskFault) -> StudyDiskFault:
        if self.fault is None:
            self.fault_spells += 1
        self.fault = fault
        return fault

    def _check_in_place(self) -> None:
        """The file open is still the one at self.path: else the folder was removed (or the file
        replaced) under us, and writing on would write into nowhere. Save, then say so."""
        if self._identity is None or identity(self.path) == self._identity:
            return
        folder = self.path.parent
        saved = save_copy(self._conn, self.path)
        if saved is not None:
            self._reconnect(saved)
        raise self._failing(faults.removed(folder, saved))

    def _reconnect(self, path: Path) -> None:
        """Go on with the saved copy, so the next action is logged where the user was told."""
        try:
            fresh = connect(path)
        except (sqlite3.Error, ValueError, OSError):
            return  # the copy is safe where the fault says; the next transaction tries again
        self._conn.close()
        self._conn = fresh
        self._conn.row_factory = sqlite3.Row
        self.path, self._identity = path, identity(path)

    def _one(self, sql: str, args: tuple = ()) -> sqlite3.Row | None:
        with self._lock, self._disk_errors():
            return self._conn.execute(sql, args).fetchone()

    def _all(self, sql: str, args: tuple = ()) -> list[sqlite3.Row]:
        with self._lock, self._disk_errors():
            return self._conn.execute(sql, args).fetchall()

    @contextmanager
    def _disk_errors(self) -> Iterator[None]:
        """A read outside a transaction that the disk fails (an I/O error) says so like a write."""
        if self._depth:
            yield  # inside a transaction, which says it itself
            return
        try:
            yield
        except sqlite3.Error as exc:
            if faults.is_disk_error(exc):
                raise self._fault(exc) from None
            raise
