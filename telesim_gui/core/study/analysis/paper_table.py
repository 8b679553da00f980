"""A study beside the TELESIM paper's Table I: each rate's mean ± sd against the paper's, and the
share of participants who built at least one tower (docs/assistance.md, "The novice, calibrated").

The paper's figures (docs/study-metrics.md, "The paper's results"): 37 participants under direct
control, each rate's mean and standard deviation across them, in percent. A condition is set
beside the paper's row for its robot (the profile's name: `baxter`, `ur3_t42`); a condition with
assistance, or on another robot, has no row of the paper to compare with and is named in a note.

"Within" is the calibration's target (issue 17): a rate's mean within one of the paper's standard
deviations of the paper's mean; the tower share within TOWER_SHARE_POINTS of the paper's.
Rates are computed as `analyze` computes them (participant_scores, describe), so this table
and summary.csv agree.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from telesim_gui.core.study.analysis.scores import ParticipantScores, mode_of
from telesim_gui.core.study.analysis.summary import describe
from telesim_gui.core.study.exports import fmt_number

PAPER_PARTICIPANTS = 37
# Table I of the paper, mean and sd (%), per robot profile.
PAPER_TABLE_I: dict[str, dict[str, tuple[float, float]]] = {
    "baxter": {"placing_rate": (77.42, 15.54), "dropping_rate": (23.83, 14.08),
               "collapse_rate": (18.44, 11.66), "still_in_place_rate": (75.21, 15.20)},
    "ur3_t42": {"placing_rate": (46.29, 17.97), "dropping_rate": (53.37, 18.63),
                "collapse_rate": (22.25, 12.46), "still_in_place_rate": (46.93, 16.75)},
}
# The share who built at least one tower (%): 85 % with Baxter, "about half" with the UR3.
PAPER_TOWER_SHARE = {"baxter": 85.0, "ur3_t42": 50.0}
TOWER_SHARE_POINTS = 15.0  # the target's tolerance on that share
TOWER_SHARE = "tower_share"  # the row's metric name: % of participants with >= 1 tower

PAPER_TABLE_COLUMNS = ("condition", "robot", "metric", "n", "mean_pct", "std_pct", "paper_mean_pct",
                       "paper_std_pct", "tolerance_pct", "within")


@dataclass(frozen=True)
class PaperRow:
    """One metric of one condition beside the paper's. Percentages; `std` None below n = 2 (and
    for the tower share, a share of people rather than a mean); `within` None without a mean."""

    condition: str
    robot: str
    metric: str
    n: int
    mean: float | None
    std: float | None
    paper_mean: float
    paper_std: float | None
    tolerance: float  # how far the mean may be from the paper's

    @property
    def within(self) -> bool | None:
        return None if self.mean is None else abs(self.mean - self.paper_mean) <= self.tolerance

    def cells(self) -> list[str]:
        within = "" if self.within is None else ("yes" if self.within else "no")
        return [self.condition, self.robot, self.metric, str(self.n),
                *(fmt_number(x, 4) for x in (self.mean, self.std, self.paper_mean, self.paper_std, self.tolerance)),
                within]


def paper_rows(scores: Sequence[ParticipantScores]) -> tuple[list[PaperRow], list[str]]:
    """(rows, notes): for every condition under direct control on a robot of the paper, its four
    rates and its tower share beside the paper's; the notes name the conditions left out."""
    rows: list[PaperRow] = []
    left_out: dict[str, str] = {}
    for condition in sorted({s.condition for s in scores}):
        of_condition = [s for s in scores if s.condition == condition]
        robot, mode = of_condition[0].task.robot, mode_of(of_condition[0])
        if robot not in PAPER_TABLE_I or mode != "direct":
            left_out[condition] = (f"robot {robot}" if robot not in PAPER_TABLE_I
                                   else f"assistance {mode}: the paper's people had direct control")
            continue
        for metric, (paper_mean, paper_std) in PAPER_TABLE_I[robot].items():
            values = [100.0 * v for v in (s.value(metric) for s in of_condition) if v is not None]
            _, mean, std, _ = describe(values)
            rows.append(PaperRow(condition, robot, metric, len(values), mean, std, paper_mean, paper_std, paper_std))
        built = sum(1 for s in of_condition if s.task.towers >= 1)
        rows.append(PaperRow(condition, robot, TOWER_SHARE, len(of_condition), 100.0 * built / len(of_condition),
                             None, PAPER_TOWER_SHARE[robot], None, TOWER_SHARE_POINTS))
    notes = [f"{c}: not compared ({why})" for c, why in left_out.items()]
    return rows, notes


_LABELS = {"placing_rate": "placing", "dropping_rate": "dropping", "collapse_rate": "collapse",
           "still_in_place_rate": "still in place", TOWER_SHARE: ">= 1 tower"}


def _pct(mean: float | None, std: float | None) -> str:
    if mean is None:
        return "—"
    return f"{mean:.1f} %" if std is None else f"{mean:.1f} ± {std:.1f} %"


def format_paper_table(rows: Sequence[PaperRow]) -> str:
    """The rows as a fixed-width text table, one block per condition."""
    header = f"{'':16}{'n':>4}  {'ours':>16}  {'paper':>16}  {'within':>12}"
    lines = []
    for condition in dict.fromkeys(r.condition for r in rows):
        mine = [r for r in rows if r.condition == condition]
        lines += [f"{condition} ({mine[0].robot}), against the paper's {PAPER_PARTICIPANTS} participants", header]
        for r in mine:
            within = "—" if r.within is None else ("yes" if r.within else "no")
            tolerance = f"±{r.tolerance:.0f} pts" if r.paper_std is None else "1 sd"
            lines.append(f"{_LABELS[r.metric]:16}{r.n:>4}  {_pct(r.mean, r.std):>16}  "
                         f"{_pct(r.paper_mean, r.paper_std):>16}  {within + ' (' + tolerance + ')':>12}")
        lines.append("")
    return "\n".join(lines).rstrip("\n")
