"""When the pipeline's process dies or hangs, the window says so and offers to restart it.

Before, the E-stop button, Space and E raised "the pipeline's process is not running", the
Connection panel still said "connected" and nothing said how to recover. Now, as soon as the
client reports the process "dead" or "hung":

- the E-stop is latched (client.trip_estop works without the process: it stops the outputs
  through shared memory, and the latch holds when a process comes back);
- a banner over the view says what stopped, with a Restart pipeline button, and the picture is
  greyed (the twin no longer follows the arm);
- the safety and gripper editors are disabled (an edit would go nowhere);
- a running recording is marked lost (its file ends where the process stopped).

Restart pipeline starts a new process on the same profile (client.restart()); the E-stop stays
latched, so nothing moves until the experimenter resets it and engages again. The app itself is
not restarted.
"""

from __future__ import annotations

import math

from PySide6.QtWidgets import QFrame, QHBoxLayout, QLabel, QPushButton

from telesim_gui.ui.pipeline_calls import GONE, health

BANNER_STYLE = ("QFrame#pipeline-banner { background: #b00020; border-radius: 4px; }"
                " QLabel { color: white; font-weight: bold; }")
LOCKED_DOCKS = ("safety", "gripper")  # editors of live values: nothing to apply them to


class PipelineBanner(QFrame):
    """A red strip over the view: what stopped, and the one action that recovers."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("pipeline-banner")
        self.setStyleSheet(BANNER_STYLE)
        row = QHBoxLayout(self)
        self.text = QLabel()
        self.text.setObjectName("pipeline-banner-text")
        self.text.setWordWrap(True)
        self.restart_button = QPushButton("Restart pipeline")
        self.restart_button.setObjectName("restart-pipeline")
        row.addWidget(self.text, 1)
        row.addWidget(self.restart_button)
        self.hide()


def pipeline_text(client) -> str:
    """The status bar's pipeline label. A pipeline that is still starting (a robot switch, Baxter
    loading for seconds) is "loading", never "stopped" nor a rate of 0 Hz and a p99 of nan."""
    if client is None:
        return "Pipeline: none"
    state = health(client)
    if state in GONE:
        return f"Pipeline stopped: {client.status().error or 'no reason given'}"
    loaded = getattr(client, "loaded", None)
    if state == "starting":
        return f"Pipeline: loading {loaded.label}…" if loaded is not None else "Pipeline: loading…"
    st = client.status()
    p99 = "" if math.isnan(st.latency_p99_ms) else f", p99 {st.latency_p99_ms:.1f} ms"
    return f"Pipeline {st.rate_hz:.0f} Hz{p99}"


def gone_message(client) -> str:
    why = getattr(client, "error", None) or ("it does not answer" if health(client) == "hung" else "no reason given")
    return f"The pipeline's process stopped: {why}"


class PipelineWatch:
    """Checked on the window's status timer; acts once per stop, and again after a restart."""

    def __init__(self, window, banner: PipelineBanner):
        self.window = window
        self.banner = banner
        self.down = False  # the current client is known to be dead or hung
        banner.restart_button.clicked.connect(self.restart)

    def check(self) -> None:
        c = self.window.controller
        state = health(c) if c is not None else "running"
        if state in GONE:
            message = gone_message(c)
            if not self.down:
                self.down = True
                self._went_down()
            # A restart answers "starting" at once; stopped again, it failed: it may be tried again.
            self.banner.restart_button.setEnabled(True)
            self.banner.text.setText(f"{message}. Every output is stopped and the E-stop latched. "
                                     "Restart the pipeline, then reset the E-stop and engage to move.")
            self.window.twin_view.set_fault("pipeline", message)
            self.window.second_view.set_fault("pipeline", message)
        elif self.down and state == "running":
            self.down = False
            self._came_back()

    def _went_down(self) -> None:
        w = self.window
        c = w.controller
        c.trip_estop("the pipeline's process stopped")  # works without the process
        self.banner.show()
        self._lock_editors(True)
        w.recordings.control.lost("the pipeline's process stopped")
        w.statusBar().showMessage(f"{gone_message(c)} — every output stopped, E-stop latched", 15_000)

    def _came_back(self) -> None:
        w = self.window
        self.banner.hide()
        w.twin_view.clear_fault("pipeline")
        w.second_view.clear_fault("pipeline")
        self._lock_editors(False)
        problems = list(getattr(w.controller, "start_problems", []) or [])
        not_back = f" Not connected again: {'; '.join(problems)}." if problems else ""
        w.statusBar().showMessage("The pipeline runs again with the E-stop latched: reset it (Ctrl+R), "
                                  f"then engage to move.{not_back}", 20_000)

    def restart(self) -> None:
        c = self.window.controller
        if c is None or not hasattr(c, "restart"):
            return
        self.banner.restart_button.setEnabled(False)  # one restart at a time
        self.banner.text.setText("Restarting the pipeline… (the E-stop stays latched)")
        try:
            c.restart()
        except (OSError, ValueError) as exc:  # the process could not even be started
            self.banner.restart_button.setEnabled(True)
            self.banner.text.setText(f"The pipeline could not be restarted: {exc}")

    def reset(self) -> None:
        """A new profile: a new client, nothing stopped yet."""
        self.down = False
        self.banner.hide()
        self._lock_editors(False)
        self.window.twin_view.clear_fault("pipeline")
        self.window.second_view.clear_fault("pipeline")

    def _lock_editors(self, locked: bool) -> None:
        for key in LOCKED_DOCKS:
            panel = self.window.docks.panels.get(key)
            if panel is not None:
                panel.setEnabled(not locked)
