"""A device's status snapshot as one line a person reads: state, rate, losses, last error."""

from __future__ import annotations


def describe_status(status) -> str:
    """For SourceStatus, OutputStatus and GripperStatus alike: each shows the fields it has."""
    parts = [status.state]
    rate = getattr(status, "rate_hz", None)
    if rate is not None and status.state == "connected":
        parts.append(f"{rate:.0f} Hz")
    dropped = getattr(status, "dropped", None)
    if dropped:
        parts.append("dropped " + ", ".join(f"{reason} {n}" for reason, n in sorted(dropped.items())))
    if status.last_error:
        parts.append(f"last error: {status.last_error}")
    return " · ".join(parts)
