"""How a simulated person brings a cube in, sets it down and leaves it: the operator model's
habits that bring towers down (issue 17; docs/assistance.md, "Collapses").

The script says what each reach is for (`Reach.purpose`: CARRY_IN, SET_DOWN, LEAVE, or nothing),
which grip change follows it (`Reach.then_grip`), where the hand goes next (`Reach.toward`) and
how much room there is under the carried cube (`Reach.room`); these habits act on those reaches
only, so the model still knows nothing of cubes or towers. Each has its parameters in
`OperatorModel`:

- **Carried in low** (`carry_low_m` ± `carry_low_spread_m`). A person carries a cube only as high
  as they judge it must go to clear what stands on its place, and judges that height by eye, in
  depth, where the held cube hides the tower's top; the careful script keeps 4 cm over it. The
  carry-in reach ends this much lower (drawn per carry, normal; negative: higher), never so low
  that the cube would meet the table (`Reach.room` less FLOOR_MARGIN_M). Lower than the room
  above the tower's top, the held cube runs into the top cube from the side and shoves it off.
  The person believes it came in over the tower: the script is not shown the offset (as the
  depth bias is), and the set-down takes it back.
- **Lined up worse, higher up** (`place_scatter_per_m`). The first cube has the target square
  painted on the table to line up with; each one above is lined up on the cube below, seen from
  a slanting view and farther from the table, and a person does that less well the taller the
  tower. The set-down reach ends off where the script meant, by a normal draw on each horizontal
  axis with a standard deviation of this × how high the cube is let go above the table
  (`Reach.room`); the person believes it is square, so the hand keeps the error as it leaves.
- **Letting go on the way down** (`release_lead_s` ± `release_lead_spread_s`). A person does not
  wait for the hand to stop before opening it: the release is planned ahead (the grip starts to
  open while the hand is still slowing down), and under teleoperation the robot lags the hand, so
  it is still moving when the fingers open. On a set-down reach followed by an opening, the grip
  starts to open this long before the reach's end on the script's clock (drawn per set-down,
  normal, clipped to [0, the reach's duration]) and opens as fast as the script's would. The cube
  leaves with the hand's speed, higher than the careful script lets go, once the opening has
  passed the pinch (grasp.py: late in the opening, so a short lead still lets go on a stopped
  hand). The grip's own lag (`grip_lag_s`) still applies on top.
- **Heading off as it rises** (`leave_drift_m` ± `leave_drift_spread_m`). Leaving a cube just set
  down, a person lifts the hand and heads for the next cube in one movement (cutting the corner
  the careful script goes round: straight up, then across); the open fingers, a few millimetres
  from the cube's faces, then drag it (and the tower under it) until they clear its top. The
  leave reach ends this much farther along, horizontally, towards where the hand goes next
  (`Reach.toward`; the body, where the script does not say), drawn per leave, normal. The person
  believes the hand went straight up: the offset is part of what the script is not shown (as the
  depth bias is), and the next reach takes it back.

Each habit has a random stream of its own and draws only on its own reaches, so with all off
(the expert) nothing is drawn and the hand is the script's.
"""

from __future__ import annotations

import numpy as np

CARRY_IN = "carry in"  # the reach that brings a held cube in over its place
SET_DOWN = "set down"  # the reach that brings a held cube down onto its place
LEAVE = "leave"  # the reach away from a cube just let go
FLOOR_MARGIN_M = 0.01  # a cube carried in low still clears the table by this much


class PlacingHabits:
    """The carry height, lining up, release lead and leave drift of one person (`model`: an
    OperatorModel)."""

    def __init__(self, model, release_rng: np.random.Generator, leave_rng: np.random.Generator,
                 carry_rng: np.random.Generator, scatter_rng: np.random.Generator, *, body_xy):
        self.model = model
        self._release_rng, self._leave_rng, self._carry_rng = release_rng, leave_rng, carry_rng
        self._scatter_rng = scatter_rng
        self._kept = np.zeros(3)  # the set-down's lining-up error, kept while leaving it
        self.body_xy = np.asarray(body_xy, float)[:2]
        self._opening: tuple[float, float, float] | None = None  # (start on the script's clock, grip, seconds)
        self.leads: list[float] = []  # each set-down's drawn lead (s), in order
        self.drifts: list[float] = []  # each leave's drawn drift (m), in order
        self.dips: list[float] = []  # each carry-in's drawn depth below the script's (m), in order
        self.scatters: list[tuple[float, float]] = []  # each set-down's drawn lining-up error (m)

    def clear(self) -> None:
        """A release of the clutch: nothing anticipated outlives it."""
        self._opening = None

    def begin(self, reach) -> None:
        """A new reach: anticipate its opening if it sets a cube down and the habit is on."""
        m = self.model
        self._opening = None
        if reach.purpose != SET_DOWN or reach.then_grip is None or not (m.release_lead_s or m.release_lead_spread_s):
            return
        lead = m.release_lead_s + m.release_lead_spread_s * self._release_rng.standard_normal()
        lead = float(np.clip(lead, 0.0, reach.duration))
        self.leads.append(lead)
        grip, seconds = reach.then_grip
        self._opening = (reach.t0 + reach.duration - lead, float(grip), max(float(seconds), 1e-6))

    def grip(self, script_t: float, grip: float) -> float:
        """The grip the person gives, the script's being `grip`: opening ahead of it once the
        anticipated opening has begun (never closing ahead, never less open than the script)."""
        if self._opening is None:
            return grip
        start, to, seconds = self._opening
        if script_t < start or to >= grip:
            return grip
        done = min((script_t - start) / seconds, 1.0)
        return min(grip, to + (grip - to) * (1.0 - done))

    def offset(self, reach) -> np.ndarray:
        """Where the reach ends, less where the script meant it to: a carry-in lower, a set-down
        off the place, a leave off it as much and farther along; zero for other reaches."""
        kept, self._kept = self._kept, np.zeros(3)
        if reach.purpose == CARRY_IN:
            return self._dip(reach)
        if reach.purpose == SET_DOWN:
            self._kept = self._scatter(reach)
            return self._kept
        if reach.purpose == LEAVE:
            return kept + self._drift(reach)
        return np.zeros(3)

    def _scatter(self, reach) -> np.ndarray:
        sd = self.model.place_scatter_per_m * max(reach.room, 0.0)
        if sd == 0.0:
            return np.zeros(3)
        e = sd * self._scatter_rng.standard_normal(2)
        self.scatters.append((float(e[0]), float(e[1])))
        return np.array([e[0], e[1], 0.0])

    def _dip(self, reach) -> np.ndarray:
        m = self.model
        if not (m.carry_low_m or m.carry_low_spread_m):
            return np.zeros(3)
        d = m.carry_low_m + m.carry_low_spread_m * self._carry_rng.standard_normal()
        d = min(d, max(reach.room - FLOOR_MARGIN_M, 0.0))
        self.dips.append(float(d))
        return np.array([0.0, 0.0, -d])

    def _drift(self, reach) -> np.ndarray:
        m = self.model
        if not (m.leave_drift_m or m.leave_drift_spread_m):
            return np.zeros(3)
        d = m.leave_drift_m + m.leave_drift_spread_m * self._leave_rng.standard_normal()
        self.drifts.append(float(d))
        ahead = self.body_xy if reach.toward is None else np.asarray(reach.toward, float)[:2]
        towards = ahead - np.asarray(reach.goal, float)[:2]
        towards /= max(float(np.linalg.norm(towards)), 1e-9)
        return np.array([*(d * towards), 0.0])
