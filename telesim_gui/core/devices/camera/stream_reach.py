"""Why a stream URL gave no video: OpenCV says only that it could not open it, so the driver
asks the network the one question a person can act on — is the host known, does anything
answer on its port — and says which."""

from __future__ import annotations

import socket
from urllib.parse import urlsplit

DEFAULT_PORTS = {"rtsp": 554, "rtsps": 322, "http": 80, "https": 443}
PROBE_S = 2.0  # one TCP connect; a camera on the lab's network answers in milliseconds


def why_unreachable(url: str, timeout: float = PROBE_S) -> str:
    parts = urlsplit(url)
    host = parts.hostname or ""
    port = parts.port or DEFAULT_PORTS.get(parts.scheme.lower(), 80)
    where = f"{host}:{port}"
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except socket.gaierror:
        return f"the host {host!r} is not known"
    except ConnectionRefusedError:
        return f"nothing answers on {where} (connection refused): is the camera or its server on?"
    except TimeoutError:
        return f"{where} does not answer within {timeout:g} s"
    except OSError as exc:
        return f"{where} cannot be reached ({exc.strerror or exc})"
    return (f"{where} answers but gives no video stream OpenCV can read: check the path, the user "
            "and password, and that it serves RTSP or MJPEG over HTTP")
