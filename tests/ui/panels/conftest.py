"""A running teleoperation session for the panels to observe, stopped after each test."""

from __future__ import annotations

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.teleop.controller import TeleopController


@pytest.fixture
def controller():
    c = TeleopController(load_profile("ur3_t42", deep=False))
    c.start()
    yield c
    c.stop()


def show(qtbot, widget):
    qtbot.addWidget(widget)
    widget.show()
    return widget
