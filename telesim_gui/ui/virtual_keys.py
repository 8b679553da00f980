"""Keyboard for the virtual controller: arrows move in the table plane, Page Up/Down up and
down, [ ] and ; ' turn the hand, G toggles the grip. One press = one small step; holding a key
repeats it (the OS's auto-repeat), which is how the hand glides."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt

STEP_M = 0.005
STEP_RAD = np.radians(3.0)

MOVES = {
    Qt.Key.Key_Up: ((STEP_M, 0, 0), (0, 0, 0)),
    Qt.Key.Key_Down: ((-STEP_M, 0, 0), (0, 0, 0)),
    Qt.Key.Key_Left: ((0, STEP_M, 0), (0, 0, 0)),
    Qt.Key.Key_Right: ((0, -STEP_M, 0), (0, 0, 0)),
    Qt.Key.Key_PageUp: ((0, 0, STEP_M), (0, 0, 0)),
    Qt.Key.Key_PageDown: ((0, 0, -STEP_M), (0, 0, 0)),
    Qt.Key.Key_BracketLeft: ((0, 0, 0), (0, 0, STEP_RAD)),
    Qt.Key.Key_BracketRight: ((0, 0, 0), (0, 0, -STEP_RAD)),
    Qt.Key.Key_Semicolon: ((0, 0, 0), (STEP_RAD, 0, 0)),
    Qt.Key.Key_Apostrophe: ((0, 0, 0), (-STEP_RAD, 0, 0)),
}
HELP = ("Virtual controller: E engage · arrows move · PgUp/PgDn up/down · [ ] yaw · ; ' roll · "
        "G grip · Ctrl+drag in the view moves the hand")


def handle_key(virtual, key) -> bool:
    """Apply a key to the virtual controller; True if it was one of its keys."""
    if key in MOVES:
        translation, rotation = MOVES[key]
        virtual.nudge(translation, rotation)
        return True
    if key == Qt.Key.Key_G:
        virtual.set_grip(0.0 if virtual.grip > 0.5 else 1.0)
        return True
    return False
