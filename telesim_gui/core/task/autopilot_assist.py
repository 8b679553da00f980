"""The autopilot with the twin's help (docs/assistance.md, "Headless and measured"): how the
scripted operator holds the assist input, waits while the twin works, and takes back a hand
that is no longer where the TCP target is.

The simulated operator's rule for `assisted_grasp`: it goes above its goal itself (the cube, or
the tower's top with the cube held) as it would under direct control, then holds the assist
input and keeps its hand still while the twin lines up, descends, closes (or sets down and
opens) and lifts; it lets go of the input once the twin has handed back, closes (or opens) its
own grip to meet the twin's, and goes on from there: straight to the carry after a grasp, to the
next cube after a place (no move of its own to the lift or the retreat: the twin took the hand
there, clear of the cubes). If the twin refuses (nothing started within
ASSIST_WAIT_S of holding) or ends without finishing, the operator does that grasp or place
itself, from where it is. `blend` needs no input: the operator moves as under direct control.

**The hand after a hand-back.** When assistance ends, the assistant re-binds: from then on the
emitted hand is the operator's moved by an offset (hand_space.Rebind), so the TCP target does
not jump. A person sees the robot and moves relative to it; the script moves to absolute poses
and judges arrival on the TCP. So the operator takes the re-bind's inverse as its own
`HandOffset`: its hand goes out as the pose it means less the re-bind, and what it means starts
again from where its hand will put the target. Its hand therefore never jumps either (the
output is continuous across the hand-back), and every later move lands where it was planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesim_gui.core.twin.transforms import quat_conjugate, quat_multiply

ASSIST_WAIT_S = 1.0  # held this long with nothing started: the twin refused, do it yourself
HANDED_BACK = "handed back"  # how the assistant's note ends when its plan is done
PICKED, PLACED = "lifted", "set down"  # … after a grasp, after a place (assisted_grasp.py)

Pose = tuple[np.ndarray, np.ndarray]


def _unit(q) -> np.ndarray:
    q = np.asarray(q, float)
    return q / np.linalg.norm(q)


class HandOffset:
    """Where the operator puts its hand for the pose it means: `out = meant ⊕ offset` (positions
    added, orientations multiplied on the right, as the re-bind does). Identity until the first
    hand-back; then the inverse of the assistant's re-bind, so the re-bind maps `out` to `meant`."""

    def __init__(self) -> None:
        self.position = np.zeros(3)
        self.orientation = np.array([0.0, 0.0, 0.0, 1.0])
        self.identity = True

    def apply(self, meant: Pose) -> Pose:
        return (np.asarray(meant[0], float) + self.position, _unit(quat_multiply(meant[1], self.orientation)))

    def meant(self, out: Pose) -> Pose:
        """The pose meant by a hand at `out` (apply's inverse)."""
        return (np.asarray(out[0], float) - self.position,
                _unit(quat_multiply(out[1], quat_conjugate(self.orientation))))

    def invert(self, rebind_position, rebind_orientation) -> None:
        """Take the re-bind's inverse (hand_space.Rebind's offset)."""
        self.position = -np.asarray(rebind_position, float)
        self.orientation = _unit(quat_conjugate(_unit(rebind_orientation)))
        self.identity = False


@dataclass
class AssistWatch:
    """What the operator has seen of the attempt it is holding the input for."""

    started: bool = False
    ended: str | None = None  # the end's note, once it has ended

    def finished(self, grip: float) -> bool:
        """The twin did what the operator held the input for: took a cube (`grip` 1: closed on
        it) or set one down (`grip` 0), and handed back; not, say, a dropped cube taken instead."""
        done = PICKED if grip > 0.5 else PLACED
        return self.ended is not None and self.ended == f"{done}: {HANDED_BACK}"


def skip_own_move(steps: list) -> None:
    """After an assist the twin finished: leave out the operator's own next move (a step marked
    `own`), since the twin took the hand there (the carrying height its plan checked the way to
    the tower from; approach_m over the tower). Only that assist's own move, the one before any
    later assist step."""
    for i, later in enumerate(steps):
        if later.kind == "assist":
            return
        if later.own:
            del steps[i]
            return
