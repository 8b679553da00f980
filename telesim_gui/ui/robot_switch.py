"""Switching the robot says what happens: unsaved edits first, then a loading state until the
new robot's pipeline runs and its renderer has drawn.

A lab saw "Pipeline stopped" and "p99 nan ms" while Baxter loaded, the old robot's picture stayed
up looking live, and the edits made in the Safety and Gripper docks were thrown away unasked. Now:

1. A live device is asked about first, as before (ui/confirm.py).
2. Edits in the docks that are not in the profile's file (the limits model's profile against
   the file as it is on disk) are offered for saving: Save… opens the limits dialog on them
   (the switch goes on once it saved), Discard switches, Cancel keeps everything.
3. Before the window blocks on loading the new profile, the old picture is greyed with
   "loading ROBOT…", the docks' titles say loading and their panels are disabled, and the
   status bar's labels say loading. The state stays until the new pipeline runs and the new
   renderer has drawn a frame (or one of them failed: their own watches then say why).

The Robot box and a study condition that names another robot (ui/study/condition_setup.py)
both switch through request(): one path, so each asks and shows the same.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer
from PySide6.QtWidgets import QMessageBox

from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import load_profile
from telesim_gui.ui.confirm import confirm_if_live
from telesim_gui.ui.pipeline_calls import GONE, health
from telesim_gui.ui.pipeline_health import LOCKED_DOCKS

LOADING = "loading"  # the twin views' fault key while a switch loads
CHECK_MS = 200
UNSAVED_NAME = "unsaved-edits"
STAYING_DOCKS = ("study", "second")  # not rebuilt with the robot (the study outlives a switch)
KEPT_DEVICES = "the connected devices were kept"  # why a switch did not happen, for kept()
KEPT_EDITS = "the edits are kept (unsaved)"
PARTS = (("safety", "the safety limits (Safety dock)"), ("gripper", "the gripper settings (Gripper dock)"),
         ("arm", "the joints' velocity caps"))


def unsaved_edits(controller) -> list[str]:
    """What the docks changed that the profile's file does not have, for people ([] if nothing)."""
    if controller is None:
        return []
    loaded = controller.loaded
    ref = str(loaded.path) if loaded.origin == "file" else loaded.label
    edited = controller.limits.profile
    try:
        on_disk = load_profile(ref, deep=False).profile
    except (ProfileInvalid, OSError, ValueError):
        return ["the limits (the profile's file could not be read to compare them)"]
    parts = [what for key, what in PARTS if getattr(edited, key) != getattr(on_disk, key)]
    if not parts and edited != on_disk:
        parts.append("the profile's limits")
    return parts


class RobotSwitch(QObject):
    def __init__(self, window):
        """`window`: the MainWindow (open_profile, edit_limits, its views, docks and labels)."""
        super().__init__(window)
        self.window = window
        self.loading: str | None = None  # the label being loaded, while the loading state shows
        self.question: QMessageBox | None = None
        self._titles: dict[str, str] = {}
        self._disabled: list = []
        self._ready_checks = 0
        self.timer = QTimer(self)
        self.timer.setInterval(CHECK_MS)
        self.timer.timeout.connect(self.check)

    def current(self) -> str | None:
        session = self.window.session
        return session.loaded.label if session is not None else None

    # --- asking ------------------------------------------------------------------------------
    def request(self, label: str, action: str | None = None, *, then: Callable[[bool], None] | None = None,
                kept: Callable[[str], None] | None = None) -> None:
        """Switch to `label` (a name, name:variant or profile file): confirm a live device
        (`action` says what for), save or drop unsaved edits, switch. Answered later, as the
        questions are: then(opened) once switched (False: the profile has problems), or
        kept(why) when the experimenter kept what is open."""
        if label == self.current():
            if then is not None:
                then(True)
            return
        confirm_if_live(self.window, self.window.controller,
                        action or f"Switch the robot to {label}? The pipeline and the renderer restart on it",
                        lambda: self._unsaved_then_switch(label, then, kept),
                        None if kept is None else lambda: kept(KEPT_DEVICES))

    def _unsaved_then_switch(self, label: str, then, kept) -> None:
        parts = unsaved_edits(self.window.controller)
        if parts:
            self._offer_save(label, parts, then, kept)
        else:
            self._switch_then(label, then)

    def _switch_then(self, label: str, then) -> None:
        opened = self.switch(label)
        if then is not None:
            then(opened)

    def _keep_edits(self, label: str, kept) -> None:
        self.window.statusBar().showMessage(f"Not switched to {label}: {KEPT_EDITS}", 6000)
        if kept is not None:
            kept(KEPT_EDITS)

    def _offer_save(self, label: str, parts: list[str], then=None, kept=None) -> None:
        w = self.window
        if self.question is not None:
            self.question.done(QMessageBox.StandardButton.Cancel)
        box = QMessageBox(QMessageBox.Icon.Question, "Unsaved edits",
                          f"Switch the robot to {label}?\n\nEdited in the docks and not saved: {'; '.join(parts)}. "
                          "They are lost when the robot switches unless you save them first.",
                          QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, w)
        box.setObjectName(UNSAVED_NAME)
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        box.setEscapeButton(QMessageBox.StandardButton.Cancel)
        box.button(QMessageBox.StandardButton.Save).setText("Save…")
        box.setModal(False)  # the E-stop button and keys stay the window's while it asks

        def answered(button: int) -> None:
            self.question = None
            if button == QMessageBox.StandardButton.Save:
                self._save_then_switch(label, then, kept)
            elif button == QMessageBox.StandardButton.Discard:
                self._switch_then(label, then)
            else:
                self._keep_edits(label, kept)

        box.finished.connect(answered)
        self.question = box
        box.show()

    def _save_then_switch(self, label: str, then=None, kept=None) -> None:
        w = self.window
        w.edit_limits()
        dialog = getattr(w, "limits_dialog", None)
        if dialog is None:
            self._keep_edits(label, kept)  # no dialog to save in: nothing switches unasked
            return
        dialog.accepted.connect(lambda: self._switch_then(label, then))
        dialog.rejected.connect(lambda: self._keep_edits(label, kept))

    # --- the switch ----------------------------------------------------------------------------
    def switch(self, label: str) -> bool:
        """Show the loading state (painted at once), then open the profile, which blocks for
        seconds on a big robot; the state stays until the new robot is ready (check()). As
        open_profile: False if the profile has problems (the problems page shows them)."""
        w = self.window
        self.show_loading(label)
        if not w.open_profile(label):
            self.finish()
            w.controls.show_invalid(label)
            return False
        self._ready_checks = 0
        self.timer.start()
        self.check()
        return True

    def show_loading(self, label: str) -> None:
        w = self.window
        self.loading = label
        old = self.current()
        for view in (w.twin_view, w.second_view):
            stale = f"\n(the picture is {old}'s: it no longer moves)" if view.has_frame and old else ""
            view.set_fault(LOADING, f"loading {label}…{stale}")
        first_run = getattr(w, "first_run", None)
        if first_run is not None:
            first_run.update_shown()  # off a greyed view: what it says matters more
        w.robot_label.setText(f"Robot: loading {label}…")
        w.pipeline_label.setText(f"Pipeline: loading {label}…")
        w.renderer_label.setText("Renderer: loading…")
        w.fps_label.setText("")
        for key, dock in w.docks.docks.items():
            if key not in STAYING_DOCKS:
                self._titles.setdefault(key, dock.windowTitle())
                dock.setWindowTitle(f"{self._titles[key]} — loading {label}…")
        self._disable_panels()
        w.statusBar().showMessage(f"Loading {label}: the pipeline and the renderer start on it…", 30_000)
        # Painted now: opening the profile keeps the event loop busy for seconds.
        for widget in (w.twin_view, w.second_view, w.statusBar(), *w.docks.docks.values()):
            widget.repaint()

    def _disable_panels(self) -> None:
        for panel in self.window.docks.panels.values():
            if panel.isEnabled() and not any(panel is p for p in self._disabled):
                panel.setEnabled(False)
                self._disabled.append(panel)

    def check(self) -> None:
        """While loading: done once the pipeline runs and the renderer drew, or one failed."""
        if self.loading is None:
            self.timer.stop()
            return
        w = self.window
        c, r = w.controller, w.renderer
        state = health(c) if c is not None else "dead"
        failed = state in GONE or r is None or r.error is not None
        if state == "starting":
            self._disable_panels()  # the new robot's panels: nothing to edit until it runs
        drawn = r is not None and r.drawn()[2] > 0
        # Twice in a row: the view polls the new frame before the veil comes off.
        self._ready_checks = self._ready_checks + 1 if state == "running" and drawn else 0
        if failed or self._ready_checks >= 2:
            label = self.loading
            self.finish()
            if not failed:
                w.statusBar().showMessage(f"{label} is ready: engage to move", 6000)

    def finish(self) -> None:
        w = self.window
        self.timer.stop()
        self.loading = None
        for view in (w.twin_view, w.second_view):
            view.clear_fault(LOADING)
        for key, title in self._titles.items():
            w.docks.docks[key].setWindowTitle(title)
        self._titles = {}
        locked = getattr(w.pipeline_watch, "down", False)  # its editors stay locked while it is down
        for key, panel in w.docks.panels.items():  # the previous robot's panels are deleted by now
            if any(panel is p for p in self._disabled) and not (locked and key in LOCKED_DOCKS):
                panel.setEnabled(True)
        self._disabled = []
