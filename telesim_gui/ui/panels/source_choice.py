"""From what the experimenter typed in the connection panel to a pose source, or a ValueError
whose message says, in their words, what to fix."""

from __future__ import annotations

from telesim_gui.core.devices.pose_source import PoseSource
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.devices.udp_source import UdpPoseSource
from telesim_gui.core.teleop.controller import TeleopController

VIRTUAL, UDP, SCRIPT = "virtual", "udp", "script"


def udp_source(host: str, port: str, device_id: str = "") -> UdpPoseSource:
    host, port = host.strip(), port.strip()
    if not host:
        raise ValueError("Enter the host to listen on, e.g. 127.0.0.1.")
    if not port.isdigit():
        raise ValueError(f"The port must be a whole number 0–65535, not {port!r}.")
    # The source checks the range and refuses non-loopback hosts; its messages say why.
    return UdpPoseSource(host, int(port), device_id.strip() or None)


def chosen_source(controller: TeleopController, kind: str, *, host: str = "", port: str = "",
                  device_id: str = "", script: str = "") -> PoseSource:
    if kind == VIRTUAL:
        return controller.virtual
    if kind == UDP:
        return udp_source(host, port, device_id)
    if kind == SCRIPT:
        kin = controller.pipeline.kin
        # Played around the TCP at home, as the command-line `--source script:NAME` does.
        return open_source(f"script:{script}", controller.loaded.profile, kin.tcp_pose(kin.home))
    raise ValueError(f"unknown kind of pose source {kind!r}")
