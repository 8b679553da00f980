"""The twin's help as the window shows and drives it (docs/assistance.md, "In the window"):

- What it does, from the pipeline's published AssistState (never the window's guess): an overlay
  at the top right of the twin view ("ASSIST · right · descending", "BLEND 0.35 → cube_1") and a
  status-bar line, both cleared when it does nothing.
- The assist key (A, held): its press and release, from the input guard, to the virtual
  controller's assist input.
- A study phase's assistance: when a phase of a condition starts (or is resumed after a crash)
  the condition's mode is set, and direct again when it ends. Pause keeps the mode: the arm is
  held anyway, and the phase goes on in it. The mode changes only while disengaged, so a phase
  whose mode differs from the running one disengages the arm first (the participant engages
  again); a refusal that raced the disengage is asked again on the next tick.
"""

from __future__ import annotations

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QLabel

from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.teleop.commands import SetAssistance
from telesim_gui.core.teleop.requests import Post
from telesim_gui.ui.pipeline_calls import fire, gone, submit

REFRESH_MS = 100  # the overlay follows a phase that lasts a fraction of a second
ASSIST_STYLE = "color: white; background: #004d99; font-weight: bold; padding: 0 6px;"
TITLES = {"assisted_grasp": "ASSIST", "blend": "BLEND"}


def overlay_text(state) -> str:
    """The twin view's line for an AssistState: "" while the twin does nothing."""
    if not state.active:
        return ""
    if state.mode == "blend":
        return f"BLEND {state.weight:.2f} → {state.goal}"
    return " · ".join(part for part in (TITLES.get(state.mode, state.mode.upper()), state.goal, state.phase) if part)


def status_text(state) -> str:
    """The status bar's line: what it does, or (not active) the mode and why it last ended."""
    if state.active:
        return overlay_text(state)
    if state.mode == "direct":
        return ""
    idle = f"{state.mode.replace('_', ' ')}: ready"
    return f"{idle} ({state.note})" if state.note else idle


class WindowAssist:
    def __init__(self, window) -> None:
        self.window = window
        self.label = QLabel()
        self.label.setObjectName("assist-label")
        # Beside the pipeline's state (ENGAGED, HOLD), before the figures a narrow window cuts off.
        window.statusBar().insertPermanentWidget(2, self.label)
        self.wanted: Assistance | None = None  # the study's, until the pipeline has taken it
        self._asking = False
        self._shown = None
        self._pipeline = None  # which pipeline process the study's mode was last set in
        self.timer = QTimer(window)
        self.timer.setInterval(REFRESH_MS)
        self.timer.timeout.connect(self.refresh)
        self.timer.start()
        window.study_link.mode.assistance_due.connect(self.due)

    # --- what the twin does --------------------------------------------------------------------
    def refresh(self) -> None:
        c = self.window.controller
        state = c.assist_state if c is not None else None
        if state is not self._shown:
            self._shown = state
            overlay, line = (overlay_text(state), status_text(state)) if state is not None else ("", "")
            self.window.twin_view.set_assist_overlay(overlay)
            self.label.setText(line)
            self.label.setStyleSheet(ASSIST_STYLE if state is not None and state.active else "")
        box = self._box()
        if box is not None:
            box.locked = ("the study's protocol sets it during a phase"
                          if self.window.study_link.mode.phase_assists else "")
        self._follow_restarts(c)
        if self.wanted is not None:
            self._ask()

    def _follow_restarts(self, c) -> None:
        """A new pipeline process (restarted, another profile) starts in direct: a phase that
        assists is set up in it again."""
        pipeline = None if c is None else (id(c), getattr(c, "restarts", 0))
        if pipeline != self._pipeline:
            self._pipeline = pipeline
            due = self.window.study_link.mode.assistance
            if c is not None and due != Assistance():
                self.wanted = due

    def _box(self):
        panel = self.window.docks.panels.get("connection")
        return getattr(panel, "assist_box", None)

    # --- the assist key ------------------------------------------------------------------------
    def key(self, held: bool) -> None:
        """The assist key went down or up (ui/input_guard_filter.py)."""
        c = self.window.controller
        if c is not None:
            fire(c.virtual.set_assist, held)

    # --- the study's phases --------------------------------------------------------------------
    def due(self, settings: Assistance) -> None:
        self.wanted = settings
        self._ask()

    def _ask(self) -> None:
        w, wanted = self.window, self.wanted
        c = w.controller
        if c is None or wanted is None or self._asking or gone(c):
            return
        if c.operator_enabled or c.status().engaged:
            w.controls.engage_toggled(False)  # the mode changes only while disengaged
            w.statusBar().showMessage(f"Assistance {wanted.mode} for this phase: the arm was disengaged, "
                                      "engage again", 8000)
        self._asking = True

        def taken(_message) -> None:
            self._asking = False
            if self.wanted == wanted:
                self.wanted = None

        def refused(message: str) -> None:
            self._asking = False
            if "only while the arm is disengaged" not in message:  # a race with the disengage: asked again
                self.wanted = None
                w.statusBar().showMessage(f"Assistance {wanted.mode} not set: {message}", 10_000)

        submit(c, Post(SetAssistance(wanted)), taken, refused)
