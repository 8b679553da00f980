"""From what the experimenter typed in the connection panel to a pose source spec, or a
ValueError whose message says, in their words, what to fix. The controller opens the spec (in
the pipeline's process, when the window runs one)."""

from __future__ import annotations

from urllib.parse import quote

from telesim_gui.core.motion.scripts import SCRIPTS

VIRTUAL, UDP, SCRIPT, AUTOPILOT = "virtual", "udp", "script", "autopilot"


def udp_spec(host: str, port: str, device_id: str = "") -> str:
    host, port = host.strip(), port.strip()
    if not host:
        raise ValueError("Enter the host to listen on, e.g. 127.0.0.1.")
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"The port must be a whole number 0–65535, not {port!r}.")
    # The source itself refuses non-loopback hosts and ports in use; its messages say why.
    spec = f"udp://{host}:{int(port)}"
    return spec + (f"?id={quote(device_id.strip())}" if device_id.strip() else "")


def chosen_source(kind: str, *, host: str = "", port: str = "", device_id: str = "", script: str = "") -> str:
    if kind == VIRTUAL:
        return "virtual"
    if kind == UDP:
        return udp_spec(host, port, device_id)
    if kind == SCRIPT:
        if script not in SCRIPTS:
            raise ValueError(f"Choose one of the built-in scripts ({', '.join(SCRIPTS)}).")
        return f"script:{script}"  # played around the TCP at home, as `run --source script:NAME`
    if kind == AUTOPILOT:
        return "autopilot"
    raise ValueError(f"unknown kind of pose source {kind!r}")
