"""The experimenter's main window: the twin, the controls (engage, E-stop, home, …), the docks.

The window owns no teleoperation state: the pipeline's own process does (TeleopClient is the
handle on it; in the window's process the pipeline would share one interpreter lock with Qt).
The window sends typed requests and never waits for their answers (ui/controls.py), trips the
E-stop, and mirrors what the process publishes (the latest command, the status) into the twin
view and the status bar on timers (ui/window_state.py).

Its safety-keeping pieces live in modules of their own: where the keys and the wheel go
(ui/input_guard_filter.py), a renderer that dies or stalls (ui/renderer_health.py), a pipeline
process that dies or hangs (ui/pipeline_health.py), asking before a live device is switched
away from (ui/confirm.py).

Study mode (ui/study/) lives in its own dock: the window hands it the twin's detections on every
poll, resets the cubes for it, and opens the robot and source each condition names.
"""

from __future__ import annotations

import base64
from dataclasses import replace

from PySide6.QtCore import QByteArray, Qt, QTimer
from PySide6.QtWidgets import QLabel, QMainWindow, QStackedWidget, QVBoxLayout, QWidget

from telesim_gui.core.app_settings import AppSettings
from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import DEFAULT_PROFILE
from telesim_gui.core.teleop.client import TeleopClient
from telesim_gui.core.twin.profile_checks import load_checked_profile
from telesim_gui.core.twin.session import TwinSession
from telesim_gui.render import camera
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui import render_fit, window_geometry
from telesim_gui.ui.assist_view import WindowAssist
from telesim_gui.ui.camera_dock import CameraDock
from telesim_gui.ui.controls import WindowControls
from telesim_gui.ui.docks import Docks
from telesim_gui.ui.input_guard_filter import InputGuard
from telesim_gui.ui.panels.widgets import ElidedLabel
from telesim_gui.ui.pipeline_calls import fire
from telesim_gui.ui.pipeline_health import PipelineBanner, PipelineWatch, pipeline_text
from telesim_gui.ui.problems_view import ProblemsView
from telesim_gui.ui.renderer_health import RendererWatch
from telesim_gui.ui.study.window_link import WindowStudy
from telesim_gui.ui.twin_feed import TwinFeed
from telesim_gui.ui.twin_renderer import close_twin, start_renderer
from telesim_gui.ui.twin_view import TwinView
from telesim_gui.ui.virtual_keys import HELP, handle_key
from telesim_gui.ui.window_recording import WindowRecording
from telesim_gui.ui.window_state import StateMirror

QWIDGETSIZE_MAX = 16_777_215  # Qt's largest widget size: no maximum

RENDER_SIZE = (640, 480)  # the first picture; then this many pixels at the view's aspect (ui/render_fit.py)
SECOND_SIZE = (320, 240)  # the second view: the study's bird's-eye view, smaller, every other frame
RENDER_MAX_FPS = 60
FEED_MS = 16  # how often the twin view's state follows the pipeline (the renderer caps its rate)


class MainWindow(QMainWindow):
    def __init__(self, robot: str | None = None, renderer: str = "auto", *, remember: bool = True,
                 offer_recovery: bool | None = None, devices: dict[str, str] | None = None):
        """`remember`: read and write the user's settings file (tests pass False).
        `offer_recovery`: once shown, offer the default study's interrupted sessions (default:
        as `remember`; see offer_study_recovery). `devices`: {"source"|"output"|"gripper": spec}
        to connect once the pipeline is up (the command line's --source, --output, --gripper),
        and "camera": [spec, …] for the Cameras dock in place of the remembered ones (--camera)."""
        super().__init__()
        self.setWindowTitle("TELESIM-GUI")
        self.prefer_renderer = renderer
        self.start_devices = dict(devices or {})
        self.remember = remember
        self.offer_recovery = remember if offer_recovery is None else offer_recovery
        self.settings, settings_problem = AppSettings.load() if remember else (AppSettings(), None)
        self.session: TwinSession | None = None
        self.controller: TeleopClient | None = None
        self.renderer: RendererProcess | None = None
        self.problems: list[str] = []
        self._sized = False
        self._build_central()
        self.controls = WindowControls(self)
        self._build_status_bar()
        self.state_mirror = StateMirror(self)
        self.docks = Docks(self)
        self.feed = TwinFeed(self)
        self._feed_timer = QTimer(self)
        self._feed_timer.setInterval(FEED_MS)
        self._feed_timer.timeout.connect(self._tick)
        self._status_timer = QTimer(self)
        self._status_timer.setInterval(250)
        self._status_timer.timeout.connect(self._refresh_status)
        self._status_timer.start()
        self.twin_view.target_drag_started.connect(self.feed.drag_started)
        self.twin_view.target_dragged.connect(self.feed.drag_to)
        self.second_view = TwinView()
        self.second_view.setObjectName("second-view")
        self.docks.add_second_view(self.second_view)
        for view, pixels, fit in ((self.twin_view, RENDER_SIZE, render_fit.fit_main),
                                  (self.second_view, SECOND_SIZE, render_fit.fit_second)):
            view.render_pixels = pixels[0] * pixels[1]
            view.render_size_wanted.connect(lambda w, h, fit=fit: fit(self, w, h))
        self._build_study()
        cameras = self.start_devices.pop("camera", None)
        self.camera_dock = CameraDock(self, self.settings.cameras if cameras is None else cameras)
        self.recordings.attach_cameras(self.camera_dock)
        self.pipeline_watch = PipelineWatch(self, self.banner)
        self.renderer_watch = RendererWatch(self)
        self.assist = WindowAssist(self)  # the twin's help: overlay, status line, A key, the study's mode
        self.input_guard = InputGuard(self, self.controls.trigger_estop, self.virtual_key, self.assist.key)
        self._restore_layout()
        self.open_profile(robot or self.settings.last_profile or DEFAULT_PROFILE)
        if settings_problem:
            self.statusBar().showMessage(settings_problem, 10_000)

    # --- building ----------------------------------------------------------------------------
    def _build_central(self) -> None:
        self.twin_view = TwinView()
        self.problems_view = ProblemsView()
        self.stack = QStackedWidget()
        self.stack.addWidget(self.twin_view)
        self.stack.addWidget(self.problems_view)
        self.banner = PipelineBanner()
        central = QWidget()
        box = QVBoxLayout(central)
        box.setContentsMargins(0, 0, 0, 0)
        box.addWidget(self.banner)
        box.addWidget(self.stack, 1)
        self.setCentralWidget(central)

    def _build_study(self) -> None:
        self.study_link = WindowStudy(self)
        self.recordings = WindowRecording(self, self.controls.toolbar)

    def _build_status_bar(self) -> None:
        self.robot_label = QLabel()
        self.state_label = QLabel()
        self.state_label.setObjectName("state-label")
        self.pipeline_label = QLabel()
        self.renderer_label = ElidedLabel("Renderer: starting…")  # a long description must not widen the window
        self.fps_label = QLabel()
        for widget in (self.robot_label, self.state_label, self.pipeline_label, self.renderer_label, self.fps_label):
            self.statusBar().addPermanentWidget(widget)
        self.statusBar().messageChanged.connect(self._make_room_for_message)
        self.statusBar().showMessage(HELP, 15_000)

    def _make_room_for_message(self, message: str) -> None:
        # A message gets only what the permanent labels leave: at 1366 pixels, with the assist
        # line, that was ~80 ("E-STOP: eve"). While one shows, the renderer's description (the
        # least urgent label; its tooltip stays whole) gives way to it.
        label = self.renderer_label
        label.setMaximumWidth(label.minimumSizeHint().width() if message else QWIDGETSIZE_MAX)

    # --- profile ------------------------------------------------------------------------------
    def open_profile(self, ref: str) -> bool:
        """Load a profile and show its twin; on bad input, show its problems instead."""
        self._stop_twin()
        self.setCursor(Qt.CursorShape.WaitCursor)
        try:
            loaded = load_checked_profile(ref)
        except ProfileInvalid as exc:
            self.problems = [str(p) for p in exc.problems]
            self.problems_view.show_problems(ref, self.problems)
            self.stack.setCurrentWidget(self.problems_view)
            self.robot_label.setText(f"Robot: {ref} (invalid)")
            self.controls.show_invalid(ref)
            self.renderer_label.setText("Renderer: none")
            return False
        finally:
            self.unsetCursor()
        self.problems = []
        self.session = TwinSession(loaded)
        self.controller = TeleopClient(loaded)
        self.controller.start()
        self.settings.last_profile = loaded.label
        self.controls.show_profile(loaded.label)
        self.robot_label.setText(f"Robot: {loaded.label} ({loaded.profile.dof} DOF)")
        self.controller.limits.changed.connect(self._show_limits)
        self.pipeline_watch.reset()
        self.renderer_watch.reset()
        self.twin_view.set_message("starting the renderer…")
        self.start_renderer()
        self.stack.setCurrentWidget(self.twin_view)
        self.docks.attach(self.controller)
        self.study_link.panel.show_autopilot(False)  # a new pipeline starts on the virtual controller
        self.feed.reset()
        self._feed_timer.start()
        self._connect_start_devices()
        self.twin_view.setFocus()  # the keys go to the view, not the box the profile was chosen in
        return True

    def start_renderer(self, views: dict | None = None) -> None:
        """A renderer process for the open profile, wired to the twin and the views. `views`:
        {"main"|"second": CameraView} to keep (a restart); else the chosen preset."""
        # At the view's own aspect once it is laid out (no letterbox), RENDER_SIZE's pixel count.
        size = self.twin_view.wanted_render_size() if self.twin_view.isVisible() else RENDER_SIZE
        self.renderer = start_renderer(self.session, self.twin_view, size, prefer=self.prefer_renderer,
                                       # Draw only when the twin or the camera changed: a static
                                       # scene must not keep a core busy (2-core lab PCs).
                                       max_fps=RENDER_MAX_FPS, on_change_only=True)
        if views and views.get("main") is not None:
            self.renderer.set_camera(views["main"])
        else:
            self.set_view(self.view_box.currentText())
        if self.second_view_action.isChecked():
            self.toggle_second_view(True, (views or {}).get("second"))

    def restart_renderer(self) -> None:
        """The renderer died or stalled: a new one, showing what the old one did."""
        old = self.renderer
        if old is None or self.session is None:
            return
        views = {which: old.camera(which) for which in ("main", "second")}
        if self.session.state_changed.is_connected(old.set_state):
            self.session.state_changed.disconnect(old.set_state)
        self.twin_view.detach()
        self.second_view.detach()
        old.stop(at_once=True)  # nothing to ask a dead or stalled process; it must not linger either
        self.start_renderer(views)
        if self.controller is not None:
            self._show_limits(self.controller.limits.profile)
        self.feed.resend()

    def _connect_start_devices(self) -> None:
        """The command line's devices (--source, --output, --gripper), for the first pipeline."""
        pending, self.start_devices = self.start_devices, {}
        panel = self.docks.panels.get("connection")
        if pending and panel is not None:
            panel.connect_at_start(pending)

    def _stop_twin(self) -> None:
        self._feed_timer.stop()
        self.docks.detach()
        self.twin_view.detach()
        self.second_view.detach()
        if self.controller is not None:
            self.recordings.control.stop()  # asked first: the process ends it with its summary as it stops
            self.controller.stop()
            self.controller = None
        close_twin(self.renderer, self.session)
        self.renderer = self.session = None

    # --- the twin follows the pipeline ---------------------------------------------------------
    def _tick(self) -> None:
        self.feed.tick()
        self.state_mirror.refresh()

    def virtual_key(self, key) -> None:
        """One of the virtual controller's keys, from wherever the focus was (ui/input_guard_filter.py)."""
        if self.controller is not None:
            fire(handle_key, self.controller.virtual, key)

    # --- actions ------------------------------------------------------------------------------
    def set_view(self, name: str) -> None:
        if self.session is not None and self.renderer is not None and name:
            w, h = self.renderer.size
            self.renderer.set_camera(camera.preset(self.session.profile, name, w / h))
            self.settings.view = name

    def trigger_estop(self) -> None:
        self.controls.trigger_estop()

    def reset_estop(self) -> None:
        self.controls.reset_estop()

    def go_home(self) -> None:
        self.controls.go_home()

    def calibrate_origin(self) -> None:
        self.controls.calibrate_origin()

    def reset_cubes(self) -> None:
        """R: the cubes back on the triangle, logged as a reset while a study phase runs."""
        self.study_link.panel.reset_cubes()  # logs, then calls reset_twin_cubes

    def reset_twin_cubes(self) -> None:
        """The cubes back on the triangle, unlogged: the Study panel's reset, once it has logged."""
        self.controls.reset_cubes()  # the task's physics holds the cubes; the view follows

    # --- study mode (ui/study/window_link.py) ------------------------------------------------------
    def set_autopilot(self, on: bool) -> None:
        self.study_link.set_autopilot(on)

    def offer_study_recovery(self):
        """Offer the default study's interrupted sessions (resume or close; nothing is lost).
        Called once after the window is shown, unless offer_recovery is False; returns the
        dialog (not modal) or None when there is nothing to offer."""
        return self.study_link.panel.setup.offer_recovery()

    def _show_limits(self, profile) -> None:
        """Planes and workspace edited live appear in the twin view at once."""
        if self.renderer is not None:
            self.renderer.set_overlays(list(profile.safety.planes), profile.safety.workspace)

    def edit_limits(self) -> None:
        """The limits dialog edits the running profile; a save applies to the pipeline at once."""
        if self.controller is None:
            return
        from telesim_gui.ui.dialogs.limits_dialog import LimitsDialog

        controller = self.controller
        loaded = replace(controller.loaded, profile=controller.limits.profile)

        def applied(saved) -> None:
            if controller is self.controller:
                controller.loaded = saved  # a saved built-in now lives in the user's folder
                controller.limits.replace(saved.profile)
                self.statusBar().showMessage(f"Limits saved to {saved.path} and applied", 6000)

        self.limits_dialog = LimitsDialog(loaded, on_applied=applied, parent=self)
        # Not modal: while it is open the E-stop button and keys of the window must still work.
        self.limits_dialog.setWindowModality(Qt.WindowModality.NonModal)
        self.limits_dialog.show()

    def toggle_second_view(self, on: bool, view=None) -> None:
        if self.renderer is None or self.session is None:
            return
        if on:
            size = self.second_view.wanted_render_size() if self.second_view.isVisible() else SECOND_SIZE
            view = view or camera.preset(self.session.profile, render_fit.SECOND_PRESET, size[0] / size[1])
            self.renderer.enable_second_view(*size, view)
            self.second_view.attach(self.renderer, "second")
        else:
            self.second_view.detach()
            self.renderer.disable_second_view()
        self.docks.docks["second"].setVisible(on)

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if not self._sized:
            self._sized = True
            # The window manager's frame is known now: the whole of it must fit on the screen.
            QTimer.singleShot(0, self._fit_to_screen)
            if not self.settings.window_state:  # a remembered layout wins
                QTimer.singleShot(0, self.docks.apply_default_sizes)
            if self.offer_recovery:
                QTimer.singleShot(0, self.offer_study_recovery)

    # --- status ---------------------------------------------------------------------------------
    def _refresh_status(self) -> None:
        self.pipeline_watch.check()
        if self.controller is not None:
            self.state_mirror.refresh()
            self.pipeline_label.setText(pipeline_text(self.controller))
        if self.renderer is None or not self.twin_view.has_frame or self.twin_view.greyed:
            self.fps_label.setText("")
            return
        stats = self.renderer.stats()
        self.fps_label.setText(f"{stats.get('last_ms', 0):.0f} ms/frame, {self.twin_view.fps:.0f} fps")

    # --- settings ---------------------------------------------------------------------------------
    def _fit_to_screen(self) -> None:
        if self.settings.window_geometry:
            window_geometry.fit_inside(self)  # remembered on a larger screen: pulled back inside
        else:
            window_geometry.open_default(self)

    def _restore_layout(self) -> None:
        window_geometry.open_default(self)  # a damaged or missing geometry falls back to this
        try:
            if self.settings.window_geometry:
                self.restoreGeometry(QByteArray(base64.b64decode(self.settings.window_geometry)))
                window_geometry.fit_inside(self)
            if self.settings.window_state:
                self.restoreState(QByteArray(base64.b64decode(self.settings.window_state)))
            if self.settings.view:
                self.view_box.setCurrentText(self.settings.view)
        except (ValueError, TypeError):
            pass  # a damaged layout is not worth a message: the default one is used

    def closeEvent(self, event) -> None:
        self._status_timer.stop()
        self.assist.timer.stop()
        self.renderer_watch.timer.stop()
        self.study_link.panel.timer.stop()
        self.study_link.mode.shut_down()  # a running phase pauses; the next start offers to resume it
        if self.remember:
            self.settings.window_geometry = base64.b64encode(bytes(self.saveGeometry())).decode()
            self.settings.window_state = base64.b64encode(bytes(self.saveState())).decode()
            try:
                self.settings.save()
            except OSError as exc:
                self.statusBar().showMessage(f"settings not saved: {exc}", 5000)
        self.recordings.close()  # replay windows and their renderer processes go with it
        self.camera_dock.close_cameras()
        self._stop_twin()
        self.input_guard.remove()
        super().closeEvent(event)

