"""The replay window: a recorded trial played back on the twin, with its cameras, timeline and
plots.

Nothing runs but the clock: no pipeline, no device. Each frame the window asks the Playback
clock where the playhead is, looks the state up in the ReplayTimeline, and — when that is
another command than the one shown — moves its own TwinSession there, whose state goes to its
own renderer process exactly as the main window's does. So what the twin shows at t is the
command the session released at (or last before) t, and each camera tile beside it the frame
that camera had taken by t. Clicking a study event's tick plays from EVENT_LEAD_S before it, so
a doubtful event can be watched and, with "Correct event…", corrected (event_corrections.py).

Keys: Space play/pause, ←/→ 5 s back/forward, Home/End the start/end.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QLabel, QMainWindow, QSplitter, QVBoxLayout, QWidget

from telesim_gui.core.config.registry import LoadedProfile
from telesim_gui.core.recording.playback import Playback
from telesim_gui.core.recording.timeline import ReplayState, ReplayTimeline
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.session import TwinSession
from telesim_gui.render import camera
from telesim_gui.render.process import RendererProcess
from telesim_gui.ui import window_geometry
from telesim_gui.ui.replay.camera_tiles import CameraTiles
from telesim_gui.ui.replay.elided_label import ElidedLabel
from telesim_gui.ui.replay.event_corrections import EventCorrections
from telesim_gui.ui.replay.plots import ReplayPlots
from telesim_gui.ui.replay.timeline_bar import TimelineBar
from telesim_gui.ui.twin_renderer import close_twin, start_renderer
from telesim_gui.ui.twin_view import TwinView

RENDER_SIZE = (640, 480)
TICK_MS = 16  # the playhead is read as often as the twin view polls its frames
SKIP_S = 5.0
EVENT_LEAD_S = 2.0  # a clicked event is played from this long before it
SIMULATED_ROBOT = "simulated robot"  # SimRobotOutput's name: its reports are no second robot to show


class ReplayWindow(QMainWindow):
    def __init__(self, timeline: ReplayTimeline, loaded: LoadedProfile, *, renderer: str | None = "auto",
                 clock: Callable[[], float] = time.monotonic) -> None:
        """`renderer`: the RendererProcess's `prefer` ("auto", "gl", "egl", "tiny"), or None for
        no picture at all (the twin's state is still computed: tests that need no pixels)."""
        super().__init__()
        self.timeline = timeline
        self.loaded = loaded
        self.setWindowTitle(f"TELESIM-GUI replay: {timeline.path.name} ({loaded.label})")
        self.resize(1280, 800)
        window_geometry.fit_inside(self)  # a 1366x768 laptop: the slider and the status line on screen
        self.playback = Playback(timeline.start, timeline.end, clock=clock)
        self.session = TwinSession(loaded)
        self.last_state: ReplayState | None = None  # what the twin shows now
        self._shown_index = -1
        self._shown_cubes = None
        self._show_ghost = len(timeline.robot_t) > 0 and timeline.robot_output != SIMULATED_ROBOT
        self._build_central()
        self._build_status_bar()
        self._connect_transport()
        self._connect_corrections()
        self.renderer: RendererProcess | None = None
        if renderer is not None:
            self.renderer = start_renderer(self.session, self.twin_view, RENDER_SIZE, prefer=renderer,
                                           on_change_only=True)
            aspect = RENDER_SIZE[0] / RENDER_SIZE[1]
            self.renderer.set_camera(camera.preset(loaded.profile, camera.PRESETS[0], aspect))
            self.twin_view.render_size_wanted.connect(self._fit_render)
        else:
            self.twin_view.set_message("no renderer")
        self._timer = QTimer(self)
        self._timer.setInterval(TICK_MS)
        self._timer.timeout.connect(self._tick)
        self._timer.start()
        self.show_time(timeline.start)

    def _fit_render(self, width: int, height: int) -> None:
        """Drawn at the view's aspect, as the main window's twin (ui/render_fit.py): a 4:3
        picture stretched over a wide view was cut at the top and blocky."""
        r = self.renderer
        if r is None or (width, height) == tuple(r.size):
            return
        profile = self.loaded.profile
        framed = r.camera() == camera.preset(profile, camera.PRESETS[0], r.size[0] / r.size[1])
        r.resize(width, height)
        if framed:
            r.set_camera(camera.preset(profile, camera.PRESETS[0], width / height))

    # --- building -------------------------------------------------------------------------------
    def _build_central(self) -> None:
        """The twin (the cameras beside it) over the plots, the timeline bar below both."""
        self.twin_view = TwinView()
        self.bar = TimelineBar(self.timeline)
        kin = ArmKinematics(self.session.world)  # the twin's own world: show_time puts the arm back
        self.plots = ReplayPlots(self.timeline, fk=lambda q: kin.tcp_pose(q)[0])
        self.camera_tiles = CameraTiles(self.timeline.cameras, self.timeline.start) if self.timeline.cameras else None
        top: QWidget = self.twin_view
        if self.camera_tiles is not None:
            top = QSplitter(Qt.Orientation.Horizontal)
            top.setObjectName("twin-and-cameras")
            top.addWidget(self.twin_view)
            top.addWidget(self.camera_tiles)
            top.setStretchFactor(0, 3)
            top.setStretchFactor(1, 2)
        split = QSplitter(Qt.Orientation.Vertical)
        split.addWidget(top)
        split.addWidget(self.plots)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 1)
        central = QWidget()
        column = QVBoxLayout(central)
        column.setContentsMargins(0, 0, 0, 0)
        column.addWidget(split, 1)
        column.addWidget(self.bar)
        self.setCentralWidget(central)

    def _build_status_bar(self) -> None:
        self.hold_label = QLabel()
        self.hold_label.setObjectName("hold-label")
        self.event_label = QLabel()
        self.event_label.setObjectName("event-label")
        # The file (or what it lacks), cut in the middle to the room left, whole in the tooltip.
        path = str(self.timeline.path)
        warning = self.timeline.warning
        self.path_label = ElidedLabel()
        self.path_label.setObjectName("path-label")
        self.path_label.set_full_text(warning or path, f"{path}\n{warning}" if warning else path)
        self.statusBar().addWidget(self.path_label, 1)
        self.statusBar().addPermanentWidget(self.hold_label)
        self.statusBar().addPermanentWidget(self.event_label)

    def _connect_transport(self) -> None:
        """The timeline bar's buttons and the keys: Space, ←/→, Home/End."""
        self.bar.seek_requested.connect(self.seek)
        self.bar.event_clicked.connect(self.show_event)
        self.bar.play_toggled.connect(self.toggle_play)
        self.bar.speed_changed.connect(self.set_speed)
        self._key("Space", self.toggle_play)
        self._key("Left", lambda: self.seek(self.playback.now() - SKIP_S))
        self._key("Right", lambda: self.seek(self.playback.now() + SKIP_S))
        self._key("Home", lambda: self.seek(self.timeline.start))
        self._key("End", lambda: self.seek(self.timeline.end))
        self._key("Ctrl+W", self.close)

    def _connect_corrections(self) -> None:
        self.corrections = EventCorrections(self.timeline, self)
        self.corrections.changed.connect(self.bar.markers.set_corrections)
        self.corrections.failed.connect(lambda why: self.statusBar().showMessage(why, 10_000))
        self.corrections.corrected.connect(self._corrected)
        self.bar.correct_requested.connect(self.correct_event)
        why = self.corrections.why_not()
        self.bar.allow_corrections(why is None, why or "Correct the last study event at or before the playhead")
        self.corrections.refresh()

    def _key(self, keys: str, slot) -> None:
        action = QAction(self)
        action.setShortcut(QKeySequence(keys))
        action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        action.triggered.connect(slot)
        self.addAction(action)

    # --- transport ------------------------------------------------------------------------------
    def toggle_play(self) -> None:
        self.bar.show_playing(self.playback.toggle())
        self.show_time(self.playback.now())

    def play(self) -> None:
        self.playback.play()
        self.bar.show_playing(True)

    def pause(self) -> None:
        self.playback.pause()
        self.bar.show_playing(False)

    def seek(self, t: float) -> None:
        self.show_time(self.playback.seek(t))

    def show_event(self, marker) -> None:
        """Play from EVENT_LEAD_S before a study event, so it can be watched as it happened."""
        self.seek(marker.t - EVENT_LEAD_S)
        self.play()

    def correct_event(self, marker=None) -> bool:
        """Open the CorrectionDialog for `marker` (default: the last event at or before the
        playhead), or its newest correction; False, and the status bar says why, if it cannot."""
        if marker is None and self.last_state is not None:
            marker = self.last_state.last_event
        tick = self.bar.markers.tick_of(marker) if marker is not None else None
        return self.corrections.open_dialog(tick.newest() if tick is not None else marker, self)

    def _corrected(self, correction) -> None:
        self.statusBar().showMessage(f"event {correction.supersedes} corrected: the journal has event "
                                     f"{correction.event_id} ({correction.event})", 10_000)
        self.show_time(self.playback.now())

    def set_speed(self, speed: float) -> None:
        self.playback.set_speed(speed)
        self.bar.show_speed(speed)

    def _tick(self) -> None:
        t = self.playback.now()
        if not self.playback.playing:
            self.bar.show_playing(False)  # it may have run to the end by itself
        if self.last_state is None or t != self.last_state.t:
            self.show_time(t)

    # --- the twin follows the playhead --------------------------------------------------------
    def show_time(self, t: float) -> None:
        state = self.timeline.state_at(t)
        self.last_state = state
        moved_arm = self.plots.follow(t)  # first: its TCP error moves the twin's arm to compute
        if moved_arm or state.index != self._shown_index or state.cubes is not self._shown_cubes:
            self._shown_index, self._shown_cubes = state.index, state.cubes
            self.session.show_command(state.q, state.gripper, dict(state.cubes))
            if self.renderer is not None:
                real = None
                if self._show_ghost and state.robot_q is not None:
                    real = dict(zip(self.timeline.joint_names, map(float, state.robot_q), strict=True))
                target = None if state.target is None else tuple(tuple(map(float, v)) for v in state.target)
                self.renderer.set_markers(target_pose=target, tcp_pose=self.session.tcp_pose(), real_joints=real)
        if self.camera_tiles is not None:
            self.camera_tiles.show_time(t)
        self.bar.show_time(t)
        self.hold_label.setText(f"holding ({state.hold_reason})" if state.hold_reason else "tracking")
        self.event_label.setText(self._event_text(state.last_event))

    def _event_text(self, event) -> str:
        if event is None:
            return "no study event yet"
        text = f"last event: {event.label} at {event.t - self.timeline.start:.1f} s"
        tick = self.bar.markers.tick_of(event)
        if tick is not None and tick.superseded_by is not None:
            text += f" (corrected: {tick.newest().label})"
        return text

    def closeEvent(self, event) -> None:
        self._timer.stop()
        self.timeline.close()  # the cameras' file
        self.twin_view.detach()
        close_twin(self.renderer, self.session)
        self.renderer = self.session = None
        super().closeEvent(event)
