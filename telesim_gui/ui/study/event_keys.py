"""The experimenter's one-key log: which key records which event.

Chosen around the window's own keys (E engage, C calibrate, H home, R reset cubes, V second
view, G grip, Space/Esc E-stop, Ctrl+R, Ctrl+L, the arrows, PgUp/PgDn, [ ] ; '): collapse is X
because C re-centres the hand. R stays the window's Reset cubes, which also logs the reset
while a phase runs, so one key does both and there is no second reset to pick wrongly.

The actions are window shortcuts: they fire wherever the focus is in the window (the twin view
included) except in a text field, which claims printable keys and Ctrl+Z for itself first.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QWidget


@dataclass(frozen=True)
class EventKey:
    kind: str
    label: str
    key: str


EVENT_KEYS: tuple[EventKey, ...] = (
    EventKey("pick", "Pick", "P"),
    EventKey("place", "Place", "L"),
    EventKey("drop", "Drop", "D"),
    EventKey("collapse", "Collapse", "X"),
    EventKey("tower", "Tower", "T"),
)
RESET_KEY = "R"  # the window's Reset cubes action
NOTE_KEY = "N"
UNDO_KEY = "Ctrl+Z"
STUDY_KEYS: tuple[str, ...] = (*(k.key for k in EVENT_KEYS), NOTE_KEY, UNDO_KEY)


def key_action(owner: QWidget, text: str, key: str, slot: Callable[[], None], tip: str = "") -> QAction:
    """An action shown as 'Text (Key)' whose key works anywhere in owner's window."""
    action = QAction(f"{text} ({key})", owner)
    action.setShortcut(QKeySequence(key))
    action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
    action.setToolTip(f"{tip or text} — {key}")
    action.triggered.connect(lambda _checked=False: slot())
    owner.addAction(action)
    return action
