"""`bench --load N`: N busy processes per core beside the run, at ordinary priority, so the
figures say what a study machine with other work on it (a browser, a video call, an encoder)
gets — the real-time loop must keep its rate with the cores this busy."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

# A pure-Python spin: as busy as a process gets, and it holds no lock the loop could wait on.
_SPIN = "while True:\n    pass\n"


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


@contextmanager
def busy_load(per_core: int) -> Iterator[int]:
    """Start `per_core` × cores spinning processes; yield how many; end them all on exit."""
    procs = [subprocess.Popen([sys.executable, "-c", _SPIN], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for _ in range(max(per_core, 0) * cores())]
    try:
        yield len(procs)
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait(10)


def load_average() -> float | None:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return None
