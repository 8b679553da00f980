"""Study-mode test helpers: a fake monotonic clock, a short two-condition protocol on the UR3
(so no test waits for another robot's meshes), and a shown, active Study panel."""

from __future__ import annotations

import pytest
import yaml

from telesim_gui.core.study.records import Participant
from telesim_gui.testing.clock import FakeClock
from telesim_gui.ui.study.study_mode import StudyMode
from telesim_gui.ui.study.study_panel import StudyPanel

PROTOCOL = {
    "schema_version": 1, "name": "pilot", "order": "latin_square", "training_s": 60, "task_s": 120,
    "conditions": [
        {"name": "A", "robot": "ur3_t42", "controller": "keyboard"},
        {"name": "B", "robot": "ur3_t42", "controller": "mouse"},
    ],
    "questionnaires": {"pre": "telesim-pre", "after_condition": ["seq"]},
}


def write_protocol(path, **changes):
    path.write_text(yaml.safe_dump(PROTOCOL | changes, sort_keys=False))
    return path


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def protocol_file(tmp_path):
    return write_protocol(tmp_path / "pilot.yaml")


@pytest.fixture
def mode(tmp_path, protocol_file, clock):
    m = StudyMode(str(protocol_file), tmp_path / "study", clock=clock)
    m.open(str(protocol_file), tmp_path / "study")
    yield m
    m.shut_down()


def activate(qtbot, widget, owned: bool = True):
    """Shown and the active window: window shortcuts only fire in the active window. `owned`:
    the test owns it, and qtbot closes it afterwards."""
    if owned:
        qtbot.addWidget(widget)
    widget.show()
    qtbot.waitExposed(widget)
    widget.windowHandle().requestActivate()
    qtbot.waitUntil(lambda: widget.isActiveWindow(), timeout=2000)
    return widget


@pytest.fixture
def panel(qtbot, mode):
    resets = []
    p = StudyPanel(mode, reset_twin=lambda: resets.append(True))
    p.resets = resets
    p.messages = []
    p.message.connect(p.messages.append)
    activate(qtbot, p)
    yield p
    p.timer.stop()


def begin(mode, number: int = 1, pid: str | None = None):
    return mode.begin(Participant(pid or f"P{number:02d}", number, consent=True))


def logged(mode) -> list[tuple[str, str]]:
    """(event, source) of the session's effective events, from the journal itself."""
    return [(e.event, e.source) for e in mode.journal.events(mode.session.session_id)]
