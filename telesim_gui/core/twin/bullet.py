"""PyBullet, imported once and quietly, and a way to hear or silence what its C++ side prints.

PyBullet prints to the process's stdout and stderr directly (its build date on import, b3Warning
lines for URDF links without inertia, the EGL plugin's GL banner). A command-line tool whose
output scripts parse, and whose errors must be one line each, cannot let those through; the
file descriptors themselves are redirected for the length of a call.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading

# Reentrant: a world built inside a captured block quiets its own URDF load too.
_lock = threading.RLock()


class CapturedOutput:
    """Collects what C code prints on fds 1 and 2 while the block runs; `.text` holds it after."""

    text = ""

    def __enter__(self):
        _lock.acquire()
        try:
            for stream in (sys.stdout, sys.stderr):
                if stream is not None:
                    stream.flush()
        except (AttributeError, ValueError):
            pass
        self._file = tempfile.TemporaryFile(mode="w+b")
        self._saved = []
        for fd in (1, 2):
            try:
                self._saved.append((fd, os.dup(fd)))
                os.dup2(self._file.fileno(), fd)
            except OSError:  # no such descriptor (a windowed app on Windows): nothing to silence
                pass
        return self

    def __exit__(self, *exc):
        try:
            for fd, saved in self._saved:
                os.dup2(saved, fd)
                os.close(saved)
            self._file.seek(0)
            self.text = self._file.read().decode(errors="replace")
            self._file.close()
        finally:
            _lock.release()


def quiet() -> CapturedOutput:
    """Silence C-level output for a block (what was printed is kept on the returned object)."""
    return CapturedOutput()


with quiet():
    import pybullet as p  # noqa: E402

__all__ = ["CapturedOutput", "p", "quiet"]
