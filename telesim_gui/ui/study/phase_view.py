"""Where the session stands, readable from across the room: participant, condition, phase, a
large countdown and how long the tower in progress has taken."""

from __future__ import annotations

import html
import math

from PySide6.QtCore import Qt
from PySide6.QtGui import QFont
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from telesim_gui.core.study.session import Step, StudySession

STEP_TEXT = {Step.READY: "ready — press Start", Step.RUNNING: "running", Step.PAUSED: "PAUSED",
             Step.QUESTIONNAIRE: "questionnaire due", Step.DONE: "session complete"}


COMPLETED = "completed"  # the journal's close reason when the last questionnaire was answered


def position_text(s: StudySession) -> str:
    """Where a session stands, in words: 'condition 1/2 (A), training phase, running'."""
    c = s.conditions[s.condition_index]
    return f"condition {s.condition_index + 1}/{len(s.conditions)} ({c.name}), {s.phase} phase, {s.step}"


def close_reason(s: StudySession) -> str | None:
    """Why a finished session closed (the session keeps what it wrote to the journal: a refresh
    may come after the journal itself was closed)."""
    return s.close_reason


def done_text(s: StudySession) -> str:
    """A finished session: all its conditions done, or ended before (and where)."""
    reason = close_reason(s)
    if reason == COMPLETED:
        return "All conditions done."
    c = s.conditions[s.condition_index]
    why = f" ({html.escape(reason)})" if reason else ""
    return (f"Session ended early{why}, in condition {s.condition_index + 1}/{len(s.conditions)} "
            f"(<b>{html.escape(c.name)}</b>), {s.phase} phase; what was logged is kept.")


def assistance_text(s: StudySession) -> str:
    """How the twin helps in the current condition, for a protocol where some condition assists
    ("" where none does: a study of direct control needs no word on it). The condition's name
    may not say it, and the experimenter must know whether the A key does anything."""
    if all(c.assistance.mode == "direct" for c in s.conditions):
        return ""
    a = s.conditions[s.condition_index].assistance
    if a.mode == "blend":
        return f"assistance: blend, up to {a.max_blend:.0%} towards the predicted cube"
    if a.mode == "assisted_grasp":
        return f"assistance: assisted grasp, A held within {a.reach_m * 100:.0f} cm of a cube"
    return "assistance: none (direct control)"


def countdown_text(remaining_s: float) -> str:
    """mm:ss rounded up: a countdown reads 00:00 only once the time is really up."""
    seconds = max(0, math.ceil(remaining_s - 1e-9))
    return f"{seconds // 60:02d}:{seconds % 60:02d}"


def elapsed_text(elapsed_s: float) -> str:
    """mm:ss rounded down, as a stopwatch counts."""
    seconds = max(0, math.floor(elapsed_s + 1e-9))
    return f"{seconds // 60:02d}:{seconds % 60:02d}"


class PhaseView(QWidget):
    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.who = QLabel("No session: open a study and add a participant.")
        self.who.setWordWrap(True)
        self.condition = QLabel()
        self.condition.setWordWrap(True)
        self.phase = QLabel()
        self.countdown = QLabel("--:--")
        self.countdown.setObjectName("countdown")
        font = QFont(self.countdown.font())
        font.setPointSize(36)
        font.setBold(True)
        font.setStyleHint(QFont.StyleHint.Monospace)
        self.countdown.setFont(font)
        self.countdown.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.tower = QLabel()
        self.tower.setObjectName("tower-time")
        self.tower.setAlignment(Qt.AlignmentFlag.AlignCenter)
        column = QVBoxLayout(self)
        column.setContentsMargins(0, 0, 0, 0)
        for label in (self.who, self.condition, self.phase, self.countdown, self.tower):
            column.addWidget(label)

    def show_session(self, s: StudySession | None) -> None:
        """Everything but the clocks: changes with the session's step, not every tick."""
        if s is None:
            self.condition.setText("")
            self.phase.setText("")
            return
        order = " → ".join(c.name for c in s.conditions)
        self.who.setText(f"<b>{s.participant.participant_id}</b> (no. {s.participant.number}) · {order}")
        c = s.condition
        if c is None:
            self.condition.setText(done_text(s))
        else:
            helps = assistance_text(s)
            self.condition.setText(f"Condition {s.condition_index + 1}/{len(s.conditions)}: "
                                   f"<b>{html.escape(c.name)}</b> — {html.escape(c.robot)}, "
                                   f"{html.escape(c.controller)}" + (f"<br>{helps}" if helps else ""))
        recovered = " (picked up after an interruption)" if s.interrupted else ""
        phase = s.phase if s.step != Step.DONE else "—"
        step = STEP_TEXT[s.step] if c is not None or close_reason(s) == COMPLETED else "session ended early"
        self.phase.setText(f"Phase: <b>{phase}</b> · {step}{recovered}")

    def show_clocks(self, s: StudySession | None) -> None:
        if s is None or s.step in (Step.QUESTIONNAIRE, Step.DONE):
            self.countdown.setText("--:--")
            self.tower.setText("")
            return
        self.countdown.setText(countdown_text(s.remaining_s))
        if s.phase_running:
            self.tower.setText(f"Tower {s.towers() + 1}: {elapsed_text(s.tower_elapsed_s())}")
        else:
            self.tower.setText("")
