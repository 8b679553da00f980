"""The experimenter's main window: the twin of the chosen profile, and what draws it."""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QComboBox, QLabel, QMainWindow, QStackedWidget, QToolBar

from telesim_gui.core.config.problems import ProfileInvalid
from telesim_gui.core.config.registry import DEFAULT_PROFILE, list_profiles, load_profile
from telesim_gui.core.twin.session import TwinSession
from telesim_gui.render import camera
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui.problems_view import ProblemsView
from telesim_gui.ui.twin_view import TwinView

RENDER_SIZE = (640, 480)
RENDER_MAX_FPS = 60


class MainWindow(QMainWindow):
    def __init__(self, robot: str | None = None, renderer: str = "auto"):
        super().__init__()
        self.setWindowTitle("TELESIM-GUI")
        self.resize(1100, 760)
        self.prefer_renderer = renderer
        self.session: TwinSession | None = None
        self.renderer: RendererProcess | None = None
        self.problems: list[str] = []

        self.twin_view = TwinView()
        self.problems_view = ProblemsView()
        self.stack = QStackedWidget()
        self.stack.addWidget(self.twin_view)
        self.stack.addWidget(self.problems_view)
        self.setCentralWidget(self.stack)
        self._build_toolbar()
        self.robot_label = QLabel()
        self.renderer_label = QLabel("Renderer: starting…")
        self.fps_label = QLabel()
        for widget in (self.robot_label, self.renderer_label, self.fps_label):
            self.statusBar().addPermanentWidget(widget)
        self._status_timer = QTimer(self)
        self._status_timer.setInterval(500)
        self._status_timer.timeout.connect(self._refresh_status)
        self._status_timer.start()
        self.open_profile(robot or DEFAULT_PROFILE)

    # --- building ----------------------------------------------------------------------------
    def _build_toolbar(self) -> None:
        bar = QToolBar("Twin")
        bar.setObjectName("twin-toolbar")
        self.addToolBar(bar)
        bar.addWidget(QLabel(" Robot "))
        self.profile_box = QComboBox()
        self.profile_box.setObjectName("profile-box")
        for entry in list_profiles():
            for variant in (None, *entry.variants):
                label = entry.name if variant is None else f"{entry.name}:{variant}"
                self.profile_box.addItem(label, label)
        self.profile_box.activated.connect(lambda i: self.open_profile(self.profile_box.itemData(i)))
        bar.addWidget(self.profile_box)
        bar.addWidget(QLabel("  View "))
        self.view_box = QComboBox()
        self.view_box.setObjectName("view-box")
        for name in camera.PRESETS:
            self.view_box.addItem(name)
        self.view_box.currentTextChanged.connect(self.set_view)
        bar.addWidget(self.view_box)
        bar.addSeparator()
        self.reset_action = QAction("Reset cubes", self)
        self.reset_action.setShortcut(QKeySequence("R"))
        self.reset_action.triggered.connect(self.reset_cubes)
        bar.addAction(self.reset_action)
        self.home_action = QAction("Home", self)
        self.home_action.setShortcut(QKeySequence("H"))
        self.home_action.triggered.connect(self.go_home)
        bar.addAction(self.home_action)

    # --- profile ------------------------------------------------------------------------------
    def open_profile(self, ref: str) -> bool:
        """Load a profile and show its twin; on bad input, show its problems instead."""
        self._stop_twin()
        self.setCursor(Qt.CursorShape.WaitCursor)
        try:
            loaded = load_profile(ref, deep=True)
        except ProfileInvalid as exc:
            self.problems = [str(p) for p in exc.problems]
            self.problems_view.show_problems(ref, self.problems)
            self.stack.setCurrentWidget(self.problems_view)
            self.robot_label.setText(f"Robot: {ref} (invalid)")
            self.renderer_label.setText("Renderer: none")
            return False
        finally:
            self.unsetCursor()
        self.problems = []
        self.session = TwinSession(loaded)
        index = self.profile_box.findData(loaded.label)
        if index < 0:
            self.profile_box.addItem(loaded.label, loaded.label)
            index = self.profile_box.count() - 1
        self.profile_box.setCurrentIndex(index)
        self.robot_label.setText(f"Robot: {loaded.label} ({loaded.profile.dof} DOF)")
        self.renderer = RendererProcess(str(loaded.path) if loaded.origin == "file" else loaded.label,
                                        *RENDER_SIZE, prefer=self.prefer_renderer,
                                        # Draw only when the twin or the camera changed: a static
                                        # scene must not keep a core busy (2-core lab PCs).
                                        max_fps=RENDER_MAX_FPS, on_change_only=True)
        self.renderer.start()
        self.session.state_changed.connect(self.renderer.set_state)
        self.twin_view.set_message("starting the renderer…")
        self.twin_view.attach(self.renderer)
        self.stack.setCurrentWidget(self.twin_view)
        self.set_view(self.view_box.currentText())
        self._wait_ready()
        return True

    def _wait_ready(self) -> None:
        # Poll instead of blocking: the window stays responsive while the renderer loads meshes.
        def check():
            if self.renderer is None:
                return
            if self.renderer.error:
                self.twin_view.set_message(f"The renderer stopped: {self.renderer.error}")
                self.renderer_label.setText("Renderer: failed")
                return
            if self.renderer.wait_ready(0):
                self.renderer_label.setText(f"Renderer: {self.renderer.renderer_detail}")
                return
            QTimer.singleShot(50, check)

        check()

    def _stop_twin(self) -> None:
        self.twin_view.detach()
        if self.renderer is not None:
            self.renderer.stop()
            self.renderer = None
        if self.session is not None:
            self.session.close()
            self.session = None

    # --- actions ------------------------------------------------------------------------------
    def set_view(self, name: str) -> None:
        if self.session is not None and self.renderer is not None and name:
            self.renderer.set_camera(camera.preset(self.session.profile, name, RENDER_SIZE[0] / RENDER_SIZE[1]))

    def reset_cubes(self) -> None:
        if self.session is not None:
            self.session.reset_cubes()
            self.statusBar().showMessage("Cubes reset", 2000)

    def go_home(self) -> None:
        if self.session is not None:
            self.session.go_home()
            self.statusBar().showMessage("Arm at home", 2000)

    def _refresh_status(self) -> None:
        if self.renderer is None or not self.twin_view.has_frame:
            self.fps_label.setText("")
            return
        stats = self.renderer.stats()
        self.fps_label.setText(f"{stats.get('last_ms', 0):.0f} ms/frame, {self.twin_view.fps:.0f} fps")

    def closeEvent(self, event) -> None:
        self._status_timer.stop()
        self._stop_twin()
        super().closeEvent(event)
