"""The thread a driver runs beside the pipeline — a receiver, a streamer, a poller — started on
connect, stopped and joined on close, the same way in every driver."""

from __future__ import annotations

import threading
from collections.abc import Callable


class DeviceThread:
    def __init__(self) -> None:
        # The Event the thread's loop waits on (`stopping.wait(period)`), so a close wakes it at
        # once rather than after its period.
        self.stopping = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def started(self) -> bool:
        """Started and not yet stopped (it may have ended by itself)."""
        return self._thread is not None

    def start(self, target: Callable[[], None], name: str) -> None:
        self.stopping.clear()
        self._thread = threading.Thread(target=target, name=name, daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 1.0, wake: Callable[[], None] | None = None) -> bool:
        """Ask the loop to end and join it for at most `timeout` s; `wake()` first breaks it out
        of a wait the Event does not end (a socket's select). False if it was not started."""
        self.stopping.set()
        thread, self._thread = self._thread, None
        if thread is None:
            return False
        if wake is not None:
            wake()
        thread.join(timeout)
        return True
