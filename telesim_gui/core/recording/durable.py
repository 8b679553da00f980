"""A recording file that is a whole MCAP file at every checkpoint, so that a kill or a power cut
leaves one any MCAP reader opens, short of at most the last checkpoint interval.

The mcap Writer writes its records to this object, which holds them in memory. Each checkpoint
(the recorder's, every FLUSH_S, right after it closed the chunk in progress) puts what is held
on disk followed by a provisional end — a DataEnd, a Footer that points to no summary, and the
closing magic — in one positioned write, then fsyncs; the next checkpoint writes over that end.
So the file on disk always ends in a Footer. The MCAP format makes the summary optional: the
mcap library's make_reader and Foxglove look for the Footer at the end, find no summary there
and read the file front to back (Foxglove calls it "unindexed"). Only `finish()` writes the
real summary the Writer built. Writing the chunks straight to the file instead would leave a
file ending inside a chunk after a kill, which make_reader refuses (RecordLengthLimitExceeded:
it reads the last bytes of a chunk as the Footer).

What a kill can still break: a kill landing inside the one write() of a checkpoint (it copies a
few hundred kB into the page cache, well under a millisecond, twice a second), or a power cut
while the disk has only part of a checkpoint. Such a file reads front to back up to its last
whole chunk (reader.py), and `telesim-gui recording repair` (repair.py) mends it.

While open, the file holds an exclusive flock: a second recorder on the same path, and repair,
refuse it rather than overwrite a live recording; the kernel drops the lock when the process
dies, however it dies.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path

from mcap.data_stream import RecordBuilder
from mcap.records import DataEnd, Footer

try:
    import fcntl
except ImportError:  # Windows: no flock; a second writer is not guarded against there
    fcntl = None

MAGIC = b"\x89MCAP0\r\n"


def provisional_end() -> bytes:
    """DataEnd (no data CRC), a Footer with no summary (offsets and CRC 0: "not present"), magic."""
    builder = RecordBuilder()
    DataEnd(data_section_crc=0).write(builder)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    return bytes(builder.end()) + MAGIC


END = provisional_end()


class RecordingBusy(OSError):
    """Another process is writing this recording (it holds the file's lock)."""

    def __init__(self, path) -> None:
        super().__init__(errno.EBUSY, "another recording is writing it", str(path))


def lock_exclusive(fd: int, path) -> None:
    """The file's exclusive lock, without waiting; RecordingBusy if a live process holds it."""
    if fcntl is None:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise RecordingBusy(path) from None


class CheckpointFile:
    """The write-only stream the mcap Writer writes to; `checkpoint()` makes it durable."""

    def __init__(self, path: Path | str) -> None:
        """OSError if the file cannot be created, RecordingBusy if another recorder has it."""
        self.name = str(path)
        # Not O_TRUNC: a file another recorder is writing must be left alone, so lock first.
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        try:
            lock_exclusive(self._fd, path)
            os.ftruncate(self._fd, 0)
        except OSError:
            os.close(self._fd)
            raise
        _sync_folder(Path(path).parent)  # a power cut must not lose the file's name either
        self._pending = bytearray()
        self._committed = 0  # bytes on disk before the provisional end
        self._finished = False
        self._closed = False
        self._end_on_disk = False  # the provisional end is there, after everything committed

    # --- what the mcap Writer calls ------------------------------------------------------------
    def write(self, data) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        return self._committed + len(self._pending)

    def flush(self) -> None:
        """Nothing: only a checkpoint reaches the disk (the Writer calls this after each chunk)."""

    # --- what the recorder calls --------------------------------------------------------------
    def checkpoint(self) -> None:
        """Everything written so far on disk, ending in the provisional end, and fsynced."""
        if self._finished or self._closed or (self._end_on_disk and not self._pending):
            return  # nothing new since the last one (an idle session): no write, no fsync
        _write_at(self._fd, bytes(self._pending) + END, self._committed)
        self._committed += len(self._pending)
        self._pending.clear()
        os.fsync(self._fd)
        self._end_on_disk = True

    def finish(self) -> None:
        """After the Writer's finish(): its real end (summary, Footer, magic) replaces the
        provisional one, and the file is cut where it ends."""
        _write_at(self._fd, bytes(self._pending), self._committed)
        self._committed += len(self._pending)
        self._pending.clear()
        os.ftruncate(self._fd, self._committed)
        os.fsync(self._fd)
        self._finished = True

    def close(self) -> None:
        """Release the file. Unfinished (writing failed): put back the provisional end after the
        last checkpoint, so the file stays readable up to it."""
        if self._closed:
            return
        self._closed = True
        try:
            if not self._finished:
                with contextlib.suppress(OSError):  # a full or vanished disk: the error is known
                    _write_at(self._fd, END, self._committed)
                    os.ftruncate(self._fd, self._committed + len(END))
                    os.fsync(self._fd)
        finally:
            os.close(self._fd)  # closing drops the lock

    def seekable(self) -> bool:
        return False  # the Writer never seeks; positions come from tell()


def _write_at(fd: int, data: bytes, offset: int) -> None:
    view = memoryview(data)
    while view:
        n = os.pwrite(fd, view, offset)
        view, offset = view[n:], offset + n


def _sync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError, AttributeError):  # not every platform opens folders
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
