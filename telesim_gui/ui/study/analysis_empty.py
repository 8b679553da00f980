"""Why an analysis tab is empty, or shows less than it could, in words for the experimenter:
too few participants or conditions for a paired test (and how many each test needs), no tower
built, no SEQ answered, and which events were counted. No Qt: the window shows these lines.

One key per tab: "summary", "towers", "tests", and each figure's stem. A tab that shows all it
could has no entry.
"""

from __future__ import annotations

from collections.abc import Sequence

from telesim_gui.core.study.analysis.paired_tests import MIN_PAIRS
from telesim_gui.core.study.analysis.run import AnalysisResult

# The exact two-sided Wilcoxon signed-rank p is at least 2 / 2**n: 0.0625 for 5 pairs, 0.031 for
# 6. Fewer pairs than this can never reach p < 0.05, whatever the data.
PAIRS_FOR_SIGNIFICANCE = 6
SOURCE_TEXT = {
    "manual": "the experimenter's events (the twin's detections where a phase has none)",
    "auto": "the twin's detections only",
    "any": "the experimenter's and the twin's events together",
}
FIGURES = ("towers_completion", "towers_time", "seq")


def counted(source: str) -> str:
    return f"Events counted: {source} — {SOURCE_TEXT.get(source, source)}."


def _names(items: Sequence[str]) -> str:
    return ", ".join(items) if items else "none"


def tests_reason(result: AnalysisResult) -> str:
    """The Paired tests tab: why it has no rows, or why some were not run."""
    need = (f"Each paired test (Wilcoxon signed-rank on every rate, towers and SEQ) needs at least "
            f"{MIN_PAIRS} participants with that metric in both conditions to run, and "
            f"{PAIRS_FOR_SIGNIFICANCE} before a two-sided p below 0.05 is possible.")
    if len(result.conditions) < 2:
        return (f"No paired test: they compare two conditions within participants, and the task phases "
                f"analysed are all in one condition ({_names(result.conditions)}). {need}")
    not_run = [t for t in result.tests if t.statistic is None]
    if not not_run:
        small = sorted({t.n for t in result.tests if t.n < PAIRS_FOR_SIGNIFICANCE})
        if small:
            return (f"Some tests have {_names([str(n) for n in small])} paired participant(s): "
                    f"fewer than {PAIRS_FOR_SIGNIFICANCE}, no p can fall below 0.05.")
        return ""
    by_reason: dict[str, list[str]] = {}
    for t in not_run:
        by_reason.setdefault(t.test.removeprefix("not run: "), []).append(f"{t.metric} ({t.condition_a} vs {t.condition_b})")
    lines = [f"{len(not_run)} of {len(result.tests)} tests were not run:"]
    lines += [f"{why}: {', '.join(metrics)}" for why, metrics in by_reason.items()]
    return " ".join([*lines[:1], "; ".join(lines[1:]) + ".", need])


def towers_reason(result: AnalysisResult) -> str:
    if result.towers:
        return ""
    return (f"No tower was built in any of the {len(result.scores)} task phase(s) analysed, so there is "
            f"nothing to tabulate or draw. {counted(result.source)}")


def seq_reason(result: AnalysisResult) -> str:
    if any(s.values for s in result.seq):
        missing = [s.condition for s in result.seq if not s.values]
        return f"No SEQ answer for {_names(missing)}." if missing else ""
    return "No SEQ answer in the study files (questionnaire.csv, or the seq column of sessions.csv)."


def summary_reason(result: AnalysisResult) -> str:
    if not result.summary:
        return f"No task phase to summarise. {counted(result.source)}"
    empty = sorted({r.metric for r in result.summary}
                   - {r.metric for r in result.summary if r.n > 0})
    if not empty:
        return ""
    return (f"No value in any condition for {_names(empty)} (a rate needs a pick counted; SEQ an answer). "
            f"{counted(result.source)}")


def empty_reasons(result: AnalysisResult) -> dict[str, str]:
    """Tab key → why it is empty or partial; tabs that show all they could are left out."""
    reasons = {"summary": summary_reason(result), "towers": towers_reason(result), "tests": tests_reason(result),
               "towers_completion": towers_reason(result), "towers_time": towers_reason(result),
               "seq": seq_reason(result)}
    return {tab: why for tab, why in reasons.items() if why}


def no_result_reasons(why: str) -> dict[str, str]:
    """Every tab, when the analysis produced nothing: the one reason, said on each."""
    text = f"Nothing to show: {why}"
    return dict.fromkeys(("summary", "towers", "tests", *FIGURES), text)
