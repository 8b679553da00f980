"""Real-time scheduling for the pipeline's thread, where the system allows it.

On a 2-core PC the loop shares the cores with the window and the renderer. Under the ordinary
time-sharing scheduler any of them may be running when a slot falls due, and the loop waits its
turn: measured beside the GUI, 458 Hz and a cycle p99 of 4.5 ms. A thread in the SCHED_FIFO
class runs as soon as it wakes and is not preempted by ordinary threads, which is what robot
control loops ask of Linux (ros2_control, UR's RTDE examples). The loop sleeps between slots,
and the kernel keeps 5 % of every second for ordinary tasks (sched_rt_runtime_us), so a fault
here cannot lock the machine.

Only the calling thread is promoted (Linux schedules threads, not processes). Without the
privilege — no root, no `rtprio` in /etc/security/limits.conf — the loop runs as before and
says so once; on Windows and macOS this is a no-op with the same kind of message.
"""

from __future__ import annotations

import os
import threading

DEFAULT_PRIORITY = 40  # mid-range: above ordinary work, below the kernel's own IRQ threads
ENV_PRIORITY = "TELESIM_RT_PRIORITY"  # 0 turns it off (a shared machine, a debugger)
HOW_TO = ("allow it with a line '@<group> - rtprio 50' in /etc/security/limits.d/ "
          "(and log in again), or run with TELESIM_RT_PRIORITY=0 to silence this")


def wanted_priority() -> int:
    """The priority asked for: the environment's TELESIM_RT_PRIORITY, else the default."""
    raw = os.environ.get(ENV_PRIORITY, "").strip()
    if not raw:
        return DEFAULT_PRIORITY
    try:
        return max(0, int(raw))
    except ValueError:
        return DEFAULT_PRIORITY


def promote_current_thread(priority: int | None = None) -> tuple[bool, str]:
    """Put the calling thread in SCHED_FIFO at `priority`: (done, what happened, for people)."""
    priority = wanted_priority() if priority is None else priority
    if priority <= 0:
        return False, "ordinary priority (real-time scheduling turned off)"
    if not hasattr(os, "sched_setscheduler") or not hasattr(os, "SCHED_FIFO"):
        return False, "ordinary priority (this system has no SCHED_FIFO)"
    top = os.sched_get_priority_max(os.SCHED_FIFO)
    priority = min(priority, top)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        return False, f"ordinary priority: real-time scheduling is not permitted ({HOW_TO})"
    except OSError as exc:
        return False, f"ordinary priority: real-time scheduling failed ({exc.strerror or exc})"
    return True, f"real-time priority (SCHED_FIFO {priority})"


def permitted(priority: int | None = None) -> bool:
    """Whether a thread of this process may be promoted (tried on a short-lived thread)."""
    result: list[bool] = []
    probe = threading.Thread(target=lambda: result.append(promote_current_thread(priority)[0]),
                             name="realtime-probe", daemon=True)
    probe.start()
    probe.join(1.0)
    return bool(result and result[0])
