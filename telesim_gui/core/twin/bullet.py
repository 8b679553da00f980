"""PyBullet, imported once and quietly.

PyBullet's C++ side prints to the process's stdout and stderr directly (its build date on import,
b3Warning lines for URDF links without inertia). A command-line tool whose output scripts parse,
and whose errors must be one line each, cannot let those through; `quiet()` silences the file
descriptors themselves for the length of a load.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading

_lock = threading.Lock()


@contextlib.contextmanager
def quiet():
    with _lock:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (AttributeError, ValueError):
            pass
        saved = []
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
        except OSError:
            yield
            return
        try:
            for fd in (1, 2):
                try:
                    saved.append((fd, os.dup(fd)))
                    os.dup2(devnull, fd)
                except OSError:
                    pass
            yield
        finally:
            for fd, copy in saved:
                os.dup2(copy, fd)
                os.close(copy)
            os.close(devnull)


with quiet():
    import pybullet as p  # noqa: E402

__all__ = ["p", "quiet"]
