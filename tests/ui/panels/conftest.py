"""Helpers for the panel tests (the running `controller` fixture is in tests/conftest.py)."""

from __future__ import annotations


def show(qtbot, widget):
    qtbot.addWidget(widget)
    widget.show()
    return widget
