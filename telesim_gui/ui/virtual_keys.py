"""Keyboard for the virtual controller: arrows move in the table plane, Page Up/Down up and
down, [ ] and ; ' turn the hand, G toggles the grip. One press = one small step; holding a key
repeats it (the OS's auto-repeat), which is how the hand glides. A is held, not pressed: the assist
input, down while the key is down (the input guard sends its press and release, and lets it go
when the window loses the keyboard)."""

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
GRIP_KEY = Qt.Key.Key_G
ASSIST_KEY = Qt.Key.Key_A  # free among the window's letters (E C H R V K G P L D X T N)
# What each key does, for the keyboard help (ui/key_help.py): one entry per key of MOVES and G,
# checked by the tests so a new key cannot go unlisted.
ROLES = {
    Qt.Key.Key_Up: "hand forward (+x)",
    Qt.Key.Key_Down: "hand back (-x)",
    Qt.Key.Key_Left: "hand left (+y)",
    Qt.Key.Key_Right: "hand right (-y)",
    Qt.Key.Key_PageUp: "hand up (+z)",
    Qt.Key.Key_PageDown: "hand down (-z)",
    Qt.Key.Key_BracketLeft: "turn the hand left (yaw)",
    Qt.Key.Key_BracketRight: "turn the hand right (yaw)",
    Qt.Key.Key_Semicolon: "roll the hand one way",
    Qt.Key.Key_Apostrophe: "roll the hand the other way",
    GRIP_KEY: "close / open the grip",
    ASSIST_KEY: "hold: the twin helps (assisted grasp: takes the approach to the cube or tower in reach)",
}
# The status bar's hint at start: short enough to fit a 1366-pixel-wide window's status bar
# beside its permanent labels; the full list is one key away.
HELP = "F1 or ? lists every key · E engages · arrows move the hand · Space or Esc: E-stop"


def handle_key(virtual, key) -> bool:
    """Apply a key to the virtual controller; True if it was one of its keys."""
    if key in MOVES:
        translation, rotation = MOVES[key]
        virtual.nudge(translation, rotation)
        return True
    if key == GRIP_KEY:
        virtual.set_grip(0.0 if virtual.grip > 0.5 else 1.0)
        return True
    return False
