"""The pipeline's own process: a TeleopController served to the window over a pipe.

In the window's process the pipeline shared one interpreter lock with Qt and pyqtgraph, and ran
at 180–370 Hz with a cycle p99 of 6–24 ms (bench-gui). Here it has an interpreter to itself.
Requests are applied by a listener thread as they arrive — the E-stop does not wait for a cycle —
and the main thread publishes a Snapshot 60 times a second.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
import traceback
from multiprocessing import connection, parent_process

SNAPSHOT_HZ = 60.0  # the window paints at ≤ 60 fps; each snapshot costs ~0.2 ms of lock
CYCLE_WAIT_S = 0.01  # a stopped or stalled loop must not stop the snapshots (they carry its error)


def _resolve(controller, path: str):
    target = controller
    for part in path.split("."):
        target = getattr(target, part)
    return target


def serve(ref: str, conn: connection.Connection, settings=None) -> None:
    """The child's entry point: build the session, then answer requests until told to stop."""
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.teleop.controller import TeleopController
    from telesim_gui.core.teleop.snapshot import take

    send_lock = threading.Lock()

    def send(message) -> None:
        with send_lock, contextlib.suppress(OSError, EOFError):  # the window may be gone
            conn.send(message)

    try:
        loaded = load_profile(ref, deep=False)
        controller = TeleopController(loaded, settings)
        controller.limits_applied.connect(lambda result: send(("limits", result, controller.loaded)))
        controller.start()
    except ProfileInvalid as exc:
        send(("failed", "; ".join(map(str, exc.problems))))
        return
    except Exception as exc:  # noqa: BLE001 - the window shows it; the child has nobody else to tell
        send(("failed", f"the pipeline could not start: {type(exc).__name__}: {exc}"))
        return
    send(("ready", os.getpid()))
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            try:
                message = conn.recv()
            except (EOFError, OSError):
                stop.set()
                return
            kind, request_id, path, args, kwargs = message
            if kind == "stop":
                stop.set()
                return
            try:
                value = _resolve(controller, path)(*args, **kwargs)
                ok = True
            except Exception as exc:  # noqa: BLE001 - a bad request is answered, not fatal
                value, ok = (str(exc) if isinstance(exc, ValueError) else
                             f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"), False
            if request_id is not None:
                send(("reply", request_id, ok, value))

    listener = threading.Thread(target=listen, name="pipeline-requests", daemon=True)
    listener.start()
    parent = parent_process()
    seen = task_seen = 0
    period = 1.0 / SNAPSHOT_HZ
    try:
        cycle_done = controller.runner.cycle_done
        while not stop.is_set() and (parent is None or parent.is_alive()):
            # Right after a cycle: taking and pickling a snapshot holds the interpreter ~0.2 ms,
            # which fits in the gap before the next slot; begun at any moment, it would often
            # land inside a cycle and stretch it (the loop waits for the lock).
            cycle_done.clear()
            cycle_done.wait(CYCLE_WAIT_S)
            snap = take(controller, seen, task_seen)
            seen, task_seen = snap.telemetry_total, snap.task_events_total
            send(("snapshot", snap))
            stop.wait(period)
    finally:
        controller.stop()
        with contextlib.suppress(OSError):
            conn.close()
        time.sleep(0)  # let the listener see the closed pipe
