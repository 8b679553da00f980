"""The pipeline's own process: a TeleopController served to the window over pipes.

In the window's process the pipeline shared one interpreter lock with Qt and pyqtgraph, and ran
at 180–370 Hz with a cycle p99 of 6–24 ms (bench-gui). Here it has an interpreter to itself.

Threads here, and why each exists:
- motion-pipeline (the runner): the 500 Hz loop; it reads the E-stop's shared trip counter
  every cycle, so its output gate closes whatever else is going on.
- estop: wakes on a byte on a pipe of its own and stops every output at once. No request
  shares that pipe, so a recording that cannot close or a driver that hangs on connect never
  delays it. If the window's end of the pipe goes, it trips too: a pipeline nobody watches stops.
- requests: typed requests (core/teleop/requests.py) dispatched by type; the ones that may take
  long (devices, recordings) are handed to `slow-requests`, so an engage or an E-stop reset is
  never stuck behind a hung network share.
- the main thread publishes a Snapshot 60 times a second, right after a cycle.
SIGTERM and SIGINT stop every output, close the recording with its summary and end the process.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import queue
import signal
import threading
import time
import traceback
from multiprocessing import connection, parent_process

from telesim_gui.core.motion.realtime import promote_current_thread, wanted_priority
from telesim_gui.core.recording import writer_start

SNAPSHOT_HZ = 60.0  # the window paints at ≤ 60 fps; each snapshot costs ~0.2 ms of lock
CYCLE_WAIT_S = 0.01  # a stopped or stalled loop must not stop the snapshots (they carry its error)
ESTOP_PRIORITY_ABOVE_LOOP = 5
STANDBY_AFTER_S = 2.0  # after ready: the recording writer started ahead (see _standby_writer_soon)


def serve(ref: str, conn: connection.Connection, estop_conn: connection.Connection, estop_shared,
          start: dict | None = None, settings=None) -> None:
    """The child's entry point. `start`: {"seen": the trip count at spawn, "latched": a reason to
    start latched (a restart), "devices": {kind: spec} to connect again}."""
    start = dict(start or {})
    send = _sender(conn)
    stop = threading.Event()
    _on_signals(stop)
    controller = _build(ref, estop_shared, start, settings, send)
    if controller is None:
        return
    problems = controller.reconnect(start.get("devices") or {})
    send(("ready", os.getpid(), problems))
    _standby_writer_soon()
    threading.Thread(target=_watch_estop, args=(controller, estop_conn, stop), name="estop", daemon=True).start()
    threading.Thread(target=_listen, args=(controller, conn, send, stop), name="requests", daemon=True).start()
    try:
        _publish(controller, send, stop)
    finally:
        # Outputs first, as an E-stop would: whatever ends this process, nothing moves after it.
        controller.estop.trip("the pipeline's process is stopping")
        controller.stop()
        writer_start.close_standby()
        with contextlib.suppress(OSError):
            conn.close()


def _standby_writer_soon() -> None:
    """A recording's writer process started ahead, so a study phase's recording opens in
    milliseconds, not the second a new interpreter takes; a little after ready, so its start
    does not compete with the window's first picture."""
    timer = threading.Timer(STANDBY_AFTER_S, writer_start.prepare_standby)
    timer.daemon = True
    timer.start()


def _sender(conn):
    lock = threading.Lock()

    def send(message) -> None:
        with lock, contextlib.suppress(OSError, EOFError, ValueError):  # the window may be gone
            conn.send(message)

    return send


def _on_signals(stop: threading.Event) -> None:
    for sig in (signal.SIGTERM, signal.SIGINT):
        with contextlib.suppress(ValueError, OSError):  # not the main thread (a test's in-process serve)
            signal.signal(sig, lambda *_: stop.set())


def _build(ref, estop_shared, start, settings, send):
    from telesim_gui.core.config.problems import ProfileInvalid
    from telesim_gui.core.config.registry import load_profile
    from telesim_gui.core.teleop.controller import TeleopController

    try:
        loaded = load_profile(ref, deep=False)
        controller = TeleopController(loaded, settings, estop_shared=estop_shared, estop_seen=start.get("seen"))
        controller.limits_applied.connect(lambda result: send(("limits", result, controller.loaded)))
        if start.get("latched"):
            controller.estop.trip(start["latched"])
        controller.start()
    except ProfileInvalid as exc:
        send(("failed", "; ".join(map(str, exc.problems))))
        return None
    except Exception as exc:  # noqa: BLE001 - the window shows it; the child has nobody else to tell
        send(("failed", f"the pipeline could not start: {type(exc).__name__}: {exc}"))
        return None
    return controller


def _watch_estop(controller, estop_conn, stop: threading.Event) -> None:
    # Above the loop's priority where allowed: a trip wakes this thread at once, whatever else
    # wants the cores (on a loaded 2-core machine an ordinary thread waited tens of ms to run).
    # It sleeps in recv until then, so it costs nothing.
    wanted = wanted_priority()
    if wanted > 0:
        promote_current_thread(wanted + ESTOP_PRIORITY_ABOVE_LOOP)
    while True:
        try:
            estop_conn.recv_bytes()
        except (EOFError, OSError):
            controller.estop.trip("the window is gone")
            stop.set()
            return
        controller.estop.sync()


def _answer(controller, request):
    from telesim_gui.core.teleop.dispatch import handle

    try:
        return True, handle(controller, request)
    except ValueError as exc:  # a refusal, for people
        return False, str(exc)
    except Exception as exc:  # noqa: BLE001 - a bad request is answered, not fatal
        return False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"


def _listen(controller, conn, send, stop: threading.Event) -> None:
    from telesim_gui.core.teleop.commands import SLOW_COMMANDS
    from telesim_gui.core.teleop.requests import IN_ORDER_WITH_SLOW, SLOW, Post

    slow: queue.SimpleQueue = queue.SimpleQueue()

    def work_slowly() -> None:
        while True:
            request_id, request = slow.get()
            ok, value = _answer(controller, request)
            if request_id is not None:
                send(("reply", request_id, ok, value))

    threading.Thread(target=work_slowly, name="slow-requests", daemon=True).start()
    while not stop.is_set():
        try:
            message = conn.recv()
        except (EOFError, OSError):
            stop.set()
            return
        if message[0] == "stop":
            stop.set()
            return
        _, request_id, request = message
        if isinstance(request, IN_ORDER_WITH_SLOW):
            request = dataclasses.replace(request, t=_event_time(controller.runner, request))
        # A command that builds something (an assistant's twin world) goes slow too.
        if isinstance(request, SLOW + IN_ORDER_WITH_SLOW) or (
                isinstance(request, Post) and isinstance(request.command, SLOW_COMMANDS)):
            slow.put((request_id, request))
            continue
        ok, value = _answer(controller, request)
        if request_id is not None:
            send(("reply", request_id, ok, value))


def _publish(controller, send, stop: threading.Event) -> None:
    from telesim_gui.core.teleop.snapshot import take

    parent = parent_process()
    seen = task_seen = assist_seen = 0
    period = 1.0 / SNAPSHOT_HZ
    cycle_done = controller.runner.cycle_done
    while not stop.is_set() and (parent is None or parent.is_alive()):
        # Right after a cycle: taking and pickling a snapshot holds the interpreter ~0.2 ms,
        # which fits in the gap before the next slot; begun at any moment, it would often
        # land inside a cycle and stretch it (the loop waits for the lock).
        cycle_done.clear()
        cycle_done.wait(CYCLE_WAIT_S)
        snap = take(controller, seen, task_seen, assist_seen)
        seen, task_seen, assist_seen = snap.telemetry_total, snap.task_events_total, snap.assist_events_total
        send(("snapshot", snap))
        stop.wait(period)
    time.sleep(0)


def _event_time(runner, request) -> float:
    """A study event's pipeline time: when the window logged it, if its clock is the loop's;
    else its arrival."""
    logged = getattr(request, "logged_monotonic", None)
    if logged is not None and runner.started_at is not None and runner.clock is time.monotonic:
        return max(0.0, logged - runner.started_at)
    return runner.now()
