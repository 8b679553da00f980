"""The recording's own processes — its writer, `run`'s cameras — above ordinary work, below the loop.

Why: on a loaded 2-core machine (two busy processes per core beside a session) a writer at
ordinary priority gets its fair share of the cores, a fifth of one or less, while writing a
500 Hz session with two cameras takes 25-40 % of one (JSON, zstd, the MCAP chunks). It fell a
minute behind, its queue overflowed (24,069 values dropped in one run) and it could not finish
the file in time; the cameras' process, starved too, captured a fifth fewer pictures.

How high is a choice, measured (docs/recordings.md, bench-record --load 2): `rr:N`, SCHED_RR at
N — below the loop's SCHED_FIFO priority (realtime.DEFAULT_PRIORITY), so the loop still preempts
it whenever a cycle falls due — is the default, 10; `nice:-N` is the other. nice -10 was not
enough: Linux shares the cores between sessions first (autogroups) and a nice value only counts
within its own, so another login's work still starved the writer (264 pictures dropped a
camera a minute at load average 16); SCHED_RR 10 dropped none at the same load, the loop at
499.9 Hz, p99 0.90 ms. What it costs ordinary work is what the writer uses, 25-40 % of one
core; a runaway one is held to the kernel's real-time share (95 %). Where SCHED_RR is not
permitted the default falls back to nice -10, then ordinary priority. The environment's
TELESIM_RECORDING_PRIORITY picks another ("off" or "0": ordinary priority).

Linux keeps nice and the scheduling class per thread, and a new thread inherits its creator's:
call `raise_priority()` on the process's first thread before it starts any other. Without the
privilege (no root, no `nice`/`rtprio` in /etc/security/limits.conf) the process runs at
ordinary priority and the returned text says so.
"""

from __future__ import annotations

import os

ENV = "TELESIM_RECORDING_PRIORITY"
DEFAULT = "rr:10"
FALLBACK = "nice:-10"  # where the default is not permitted
LOOP_PRIORITY = 40  # realtime.DEFAULT_PRIORITY (core/motion is not imported by the writer's child)


def parse(spec: str) -> tuple[str, int] | str:
    """("nice", n), ("rr", n) or ("off", 0); or why `spec` is not one (a sentence)."""
    text = spec.strip().lower()
    if text in ("", "0", "off"):
        return "off", 0
    kind, _, number = text.partition(":")
    try:
        value = int(number)
    except ValueError:
        value = None
    if kind == "nice" and value is not None and -20 <= value <= 19:
        return "nice", value
    if kind == "rr" and value is not None and 1 <= value < LOOP_PRIORITY:
        return "rr", value
    return (f"{ENV}={spec!r} is not a priority: nice:N (N -20..19), rr:N (N 1..{LOOP_PRIORITY - 1}, "
            f"below the loop's SCHED_FIFO {LOOP_PRIORITY}) or off")


def raise_priority(spec: str | None = None) -> str:
    """Put the calling thread (and the threads it starts from now on) at `spec`'s priority, or
    the environment's, or DEFAULT; what happened, for people."""
    if spec is None:
        spec = os.environ.get(ENV)
        if spec is None:  # the default, else its fallback
            said = _apply(DEFAULT)
            return said if not said.startswith("ordinary") else _apply(FALLBACK)
    return _apply(spec)


def _apply(spec: str) -> str:
    parsed = parse(spec)
    if isinstance(parsed, str):
        return f"ordinary priority: {parsed}"
    kind, value = parsed
    try:
        if kind == "nice":
            os.setpriority(os.PRIO_PROCESS, 0, value)
            return f"nice {value}"
        if kind == "rr":
            os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(value))
            return f"SCHED_RR {value}"
    except PermissionError:
        return f"ordinary priority: {spec} is not permitted here"
    except (OSError, AttributeError) as exc:  # AttributeError: a system without these calls
        return f"ordinary priority: {spec} failed ({getattr(exc, 'strerror', None) or exc})"
    return "ordinary priority"
