"""Bounded waits for the conformance checks: on a loaded 2-core machine a driver's thread may be
late by a lot, so every wait is on a condition with a generous limit, and nothing is timed."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any


def wait_until(condition: Callable[[], Any], timeout: float, poke: Callable[[], None] | None = None,
               every: float = 0.01) -> Any:
    """`condition()`'s first truthy value, polled (after `poke()`, which feeds a stand-in) until
    `timeout` s pass; then the last (falsy) value."""
    deadline = time.monotonic() + timeout
    while True:
        if poke is not None:
            poke()
        value = condition()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(every)


def returns_within(call: Callable[[], Any], timeout: float, what: str) -> Any:
    """`call()`'s value, run on a thread of its own; AssertionError naming `what` if it has not
    returned after `timeout` s (a hang, not a slow call: the limit is seconds). What it raised is
    raised here."""
    result: dict[str, Any] = {}

    def run() -> None:
        try:
            result["value"] = call()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            result["error"] = exc

    thread = threading.Thread(target=run, name=f"conformance: {what}", daemon=True)
    thread.start()
    thread.join(timeout)
    assert not thread.is_alive(), f"{what} had not returned after {timeout:.0f} s"
    if "error" in result:
        raise result["error"]
    return result.get("value")
