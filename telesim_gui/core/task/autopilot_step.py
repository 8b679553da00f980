"""One step of the autopilot's script (autopilot.py plays them in order): a move of the hand,
a change of grip, a wait, a mark of what was done, a reset of the cubes, or an assist the twin
is asked for, with what the operator is told about each move (operator_model.py's Reach)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Step:
    kind: str  # move | grip | wait | mark | reset | assist
    pose: tuple[np.ndarray, np.ndarray] | None = None
    grip: float = 0.0  # grip: the grip to end at; assist: the grip the twin leaves
    seconds: float = 0.0
    mark: str = ""
    cube: str = ""
    fallback: tuple[Step, ...] = ()  # assist: what to do oneself if the twin does not
    near: str = ""  # move: ends early once the assist can start for this cube (_in_reach)
    rest: np.ndarray | None = None  # … held: once it is that near where it will rest on the tower
    purpose: str = ""  # move: what the reach is for, told to the operator (Reach.purpose)
    level: int = 0  # a set-down move: the tower level it sets the cube on
    toward: np.ndarray | None = None  # a leave move: where the hand goes after it (Reach.toward)
    room: float = 0.0  # carry-in and set-down moves: how far below the goal the held cube meets the table
    own: bool = False  # a move left out when the twin finished the assist before it (skip_own_move)
