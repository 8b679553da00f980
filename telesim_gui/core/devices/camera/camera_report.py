"""What the window says of one camera of a CameraSet, in one line: "camera:0 · 29.8 fps · 3
dropped" while it runs, the reason in words while it is lost or could not be opened.

The spec is shown as it was typed, except a stream's password, which is shown as *** (a label is
on screen and in screenshots; the spec with its password stays in the settings file only)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from telesim_gui.core.devices.camera.spec import URL, redact

ReportState = Literal["opening", "connected", "error", "disconnected"]


@dataclass(frozen=True)
class CameraReport:
    spec: str  # as shown: a password as ***
    state: ReportState
    fps: float = 0.0  # frames captured during the last second
    dropped: int = 0  # captured frames nobody took before a newer one replaced them
    message: str | None = None  # why it is in "error" (the camera's name left off), or a note
    can_retry: bool = False  # it never opened; connect() does not retry by itself (reopen())
    simulated: bool = False

    @property
    def line(self) -> str:
        """The whole line: the spec, then how it runs or why it does not."""
        if self.state == "error":
            return f"{self.spec} · {self.message or 'not working'}"
        line = f"{self.spec} · {self.brief}"
        return f"{line} · {self.message}" if self.message and self.state == "connected" else line

    @property
    def brief(self) -> str:
        """How it runs in a few words, for beside a spec that may be elided: "29.8 fps · 3
        dropped", "opening…", "lost" (why is said where there is room for it)."""
        if self.state == "connected":
            return f"{self.fps:.1f} fps · {self.dropped} dropped"
        if self.state == "opening":
            return "opening…"
        if self.state == "error":
            return "not open" if self.can_retry else "lost"
        return "closed"


def shown_spec(spec: str) -> str:
    """`spec` with a URL's password, if any, as ***."""
    match = URL.search(spec)
    if match is None:
        return spec
    return spec[:match.start()] + redact(spec[match.start():])


def without_name(message: str | None, name: str) -> str | None:
    """A camera's message without its leading "camera:…: ", which the line already starts with."""
    if message and message.startswith(f"{name}: "):
        return message[len(name) + 2:]
    return message
