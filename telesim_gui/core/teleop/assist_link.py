"""The twin's help in the live session (docs/assistance.md, "In the window"): the controller's pose
source wrapped in an AssistedSource for the mode the window (or a study phase) set, its state for
the window to show, its starts and ends for the study to log, and its state for the recording.

- The mode changes only while the clutch holds no hand: a change while engaged is refused with a
  message, never applied mid-motion (a new assistant has no offset of its own: swapping one in
  under a bound clutch would make the target jump, and ending the old one first is what a
  disengage does anyway). Checked on the caller's thread, and again on the loop's at the swap.
- The assistant is built on the caller's thread (a twin world of its own, a planner thread): a
  request thread in the pipeline's process, never the 500 Hz loop's. The swap itself is a loop
  command, between two cycles; the old assistant is closed on the caller's thread again (closing
  joins its planner thread).
- Every new pose source is wrapped again (SourceChanged), so a new device keeps the mode.
- On the loop, after each cycle: the state is read (replaced whole by the assistant) and its
  events drained into a numbered list any thread reads with `events_since` (the snapshot's way,
  like the task's events). O(1) when nothing happened.
"""

from __future__ import annotations

import threading
import time
from collections import deque

from telesim_gui.core.recording.taps import AssistTap
from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.task.assist.assisted_source import (
    Assistant,
    AssistedSource,
    AssistEvent,
    AssistState,
)

ENGAGED = ("the assistance mode changes only while the arm is disengaged: disengage (E), then "
           "choose the mode again")
SWAP_TIMEOUT_S = 10.0  # the loop takes a command within a cycle; this is for a loop that has stopped
EVENTS_KEPT = 1000


class _Swap:
    """One mode change, handed to the loop; the caller waits for its answer."""

    def __init__(self, settings: Assistance, assistant: Assistant | None) -> None:
        self.settings, self.assistant = settings, assistant
        self.lock = threading.Lock()
        self.done = threading.Event()
        self.refused = ""
        self.cancelled = False
        self.old: Assistant | None = None


class AssistLink:
    def __init__(self, controller) -> None:
        self._c = controller
        self.settings = Assistance()  # direct
        self.assistant: Assistant | None = None
        self.state = AssistState()  # replaced whole on the loop; any thread reads it
        self._events: deque[tuple[int, AssistEvent]] = deque(maxlen=EVENTS_KEPT)
        self._total = 0
        self._lock = threading.Lock()  # the events list: written on the loop, read by the snapshot
        self._changing = threading.Lock()  # one mode change at a time
        self._tapped, self._tap = None, None  # the recording being fed, and its tap

    def handlers(self) -> dict:
        """The loop commands this link answers (the controller's table)."""
        return {_Swap: self._apply}

    # --- on the caller's thread ---------------------------------------------------------------
    def set(self, settings: Assistance) -> str:
        """Assist in `settings`' mode from now on; what was done, or ValueError saying why not."""
        if not isinstance(settings, Assistance):
            raise ValueError(f"SetAssistance takes the protocol's Assistance settings, not {type(settings).__name__}")
        with self._changing:
            if settings == self.settings:
                return f"assistance: {settings.mode} (unchanged)"
            if self._c.pipeline.clutch.engaged:
                raise ValueError(ENGAGED)
            swap = _Swap(settings, self._build(settings))
            self._c.runner.post(swap)
            swap.done.wait(SWAP_TIMEOUT_S)
            with swap.lock:
                swap.cancelled = not swap.done.is_set()
            unused = swap.assistant if swap.cancelled or swap.refused else swap.old
            if unused is not None:
                unused.close()
            if swap.cancelled:
                raise ValueError(f"the pipeline did not take the assistance change within {SWAP_TIMEOUT_S:.0f} s "
                                 "(is it running?)")
            if swap.refused:
                raise ValueError(swap.refused)
            return f"assistance: {settings.mode}"

    def _build(self, settings: Assistance) -> Assistant | None:
        if settings.mode == "direct":
            return None
        c = self._c
        try:
            # The window's E-stop counter too: a trip the pipeline has not acted on yet ends it.
            return Assistant.for_pipeline(settings, c.loaded, c.pipeline, c.task,
                                          estop=lambda: c.estop.latched, threaded=True)
        except Exception as exc:  # noqa: BLE001 - a twin that cannot be built refuses the mode, in words
            raise ValueError(f"assistance {settings.mode} could not be set up: {type(exc).__name__}: {exc}") from exc

    def close(self) -> None:
        """The session ends (the loop has stopped)."""
        assistant, self.assistant = self.assistant, None
        if assistant is not None:
            assistant.close()

    # --- on the pipeline's thread -----------------------------------------------------------------
    def _apply(self, swap: _Swap) -> None:
        with swap.lock:
            if swap.cancelled:
                return
            if self._c.pipeline.clutch.engaged:  # engaged since the caller looked
                swap.refused = ENGAGED
            else:
                self.cycle()
                self._end_if_active("the assistance mode changed")
                swap.old, self.assistant, self.settings = self.assistant, swap.assistant, swap.settings
                self._wrap()
                # A new stream for the guard and the filter (the wrapper's samples are in the robot
                # frame); the clutch holds nothing, so nothing is let go that was followed.
                self._c.pipeline.forget_source()
                self.state = self.assistant.state if self.assistant is not None else AssistState()
            swap.done.set()

    def source_changed(self) -> None:
        """A new pose source drives: wrapped again, in the same mode, from a clean start."""
        if self.assistant is None:
            return
        self.cycle()
        self._end_if_active("a new pose source")
        self._wrap()
        self.state = self.assistant.state

    def _wrap(self) -> None:
        c = self._c
        if self.assistant is None:
            c.runner.source = c.source
            return
        self.assistant.forget()
        c.runner.source = AssistedSource(c.source, self.assistant)

    def _end_if_active(self, why: str) -> None:
        """An assistant let go while it helped (the clutch let go this very cycle, before its next
        sample): its end is said here, since it will see no sample again."""
        state = self.assistant.state if self.assistant is not None else self.state
        if state.active:
            self._add([AssistEvent("assist_end", time.monotonic(), state.mode, state.goal, why)])

    def cycle(self) -> None:
        """After each cycle: the state as the assistant left it, and its new events."""
        assistant = self.assistant
        if assistant is None:
            return
        self.state = assistant.state
        events = assistant.take_events()
        if events:
            self._add(events)

    def record(self, recording, t: float) -> None:
        """Into the running recording (a LiveRecording), this cycle's state (core/recording/taps.py)."""
        if self._tapped is not recording:
            self._tapped, self._tap = recording, AssistTap(recording.recorder)
        self._tap.cycle(t, self.state)

    def _add(self, events: list[AssistEvent]) -> None:
        with self._lock:
            for event in events:
                self._total += 1
                self._events.append((self._total, event))

    # --- any thread ------------------------------------------------------------------------------
    def events_since(self, seen: int) -> tuple[int, list[AssistEvent]]:
        """(the count so far, the events numbered after `seen`), oldest first."""
        with self._lock:
            return self._total, [event for number, event in self._events if number > seen]
