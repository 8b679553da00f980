"""A getting-started card over the twin view: what to press first, and what the colours mean.

A new experimenter saw an arm and nothing saying what to do (engage? move? how to stop?). The
card shows on the first start (AppSettings.first_run_seen remembers it was shown) and, after
that, whenever nothing is connected and nothing engaged (the virtual controller on the twin);
engaging hides it at once, so it never covers an arm that moves. "Got it" hides it for the
window's life.

It is a child widget laid over the view that takes no focus, ever: Space and Esc must reach
the E-stop, and the arrows the virtual controller, while it is up. The keys it names are read
from the window's actions, and the colours from the renderer's own constants, so neither goes
stale.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import QFrame, QHBoxLayout, QLabel, QPushButton, QVBoxLayout

from telesim_gui.render.ghost_robot import GHOST_RGB
from telesim_gui.render.scene_overlays import (
    AXIS_RGBA,
    PLANE_DISABLED,
    PLANE_ENABLED,
    TARGET_RGBA,
    TCP_RGBA,
    WORKSPACE_RGBA,
)
from telesim_gui.ui.confirm import live_devices
from telesim_gui.ui.key_help import key_text

NAME = "first-run-overlay"
CHECK_MS = 300  # engaging hides the card within a third of a second
MARGIN = 12
MAX_WIDTH = 430
STYLE = ("QFrame#first-run-overlay { background: rgba(20, 22, 26, 215); border: 1px solid #5c6370;"
         " border-radius: 6px; } QLabel { color: #f0f0f0; } QPushButton { padding: 2px 10px; }")


def _hex(rgba) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in rgba[:3])


def _swatch(rgba, what: str) -> str:
    return f"<span style='color:{_hex(rgba)}; font-size:large'>&#9632;</span> {what}"


def colours() -> list[str]:
    """One line per thing the twin draws over the arm, in its colour."""
    axes = " ".join(f"<span style='color:{_hex(c)}'>{n}</span>" for c, n in zip(AXIS_RGBA, "xyz", strict=True))
    return [_swatch(TARGET_RGBA, "orange ball: the target, where the hand asks the gripper to go"),
            _swatch(TCP_RGBA, "cyan dot: the gripper's tool point, where it is"),
            _swatch(GHOST_RGB, "see-through blue arm: the real robot as it reports itself"),
            _swatch(PLANE_ENABLED[1], "red sheets: safety planes the arm stops at"
                    f" (<span style='color:{_hex(PLANE_DISABLED[1])}'>grey</span>: switched off)"),
            _swatch(WORKSPACE_RGBA, "yellow box: the workspace the hand is kept in"),
            f"bars on the markers: {axes} axes"]


def _keys(window, name: str, fallback: str) -> str:
    action = getattr(window, name, None)
    keys = [key_text(k) for k in action.shortcuts()] if action is not None else []
    return " or ".join(keys) if keys else fallback


def steps(window) -> list[str]:
    engage, estop = _keys(window, "engage_action", "E"), _keys(window, "estop_action", "Space or Esc")
    reset = _keys(window, "reset_estop_action", "Ctrl+R")
    return [f"<b>{engage}</b> (Engage in the toolbar): the virtual controller's hand drives the arm;"
            f" {engage} again lets go and the arm holds.",
            "<b>Arrows</b> move the hand on the table, <b>PgUp/PgDn</b> up and down, <b>[ ]</b> and"
            " <b>; '</b> turn it, <b>G</b> grips. Or Ctrl+drag the hand in the view. <b>A</b> held"
            " near a cube: the twin finishes the grasp (if the Assistance box or the study allows it).",
            f"<b>{estop}</b>: E-stop, every output stops. {reset} resets it; then engage again to move.",
            "Drag to turn the camera, right-drag to pan, the wheel zooms. <b>F1</b> or <b>?</b> lists every key."]


class FirstRunOverlay(QFrame):
    def __init__(self, view, window, settings=None):
        """`view`: the twin view it lies over; `window`: the MainWindow (its controller, its
        actions); `settings`: the AppSettings that remember it was seen (window.settings)."""
        super().__init__(view)
        self.setObjectName(NAME)
        self.setStyleSheet(STYLE)
        self.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.view, self.window_ = view, window
        self.settings = settings if settings is not None else window.settings
        self.first_start = not self.settings.first_run_seen
        self.dismissed = False
        self._build()
        self._follow = _ResizeFollower(view, self.place)
        self.timer = QTimer(self)
        self.timer.setInterval(CHECK_MS)
        self.timer.timeout.connect(self.update_shown)
        self.timer.start()
        self.update_shown()

    def _build(self) -> None:
        box = QVBoxLayout(self)
        box.setContentsMargins(14, 10, 14, 10)
        head = QHBoxLayout()
        title = QLabel("<b>Getting started</b>")
        self.got_it = QPushButton("Got it")
        self.got_it.setObjectName("first-run-dismiss")
        self.got_it.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # a click hides it; the keys stay with the view
        self.got_it.clicked.connect(self.dismiss)
        head.addWidget(title, 1)
        head.addWidget(self.got_it)
        box.addLayout(head)
        self.text = QLabel()
        self.text.setObjectName("first-run-text")
        self.text.setWordWrap(True)
        self.text.setTextFormat(Qt.TextFormat.RichText)
        self.text.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        box.addWidget(self.text)
        self.refresh_text()

    def refresh_text(self) -> None:
        items = "".join(f"<li>{s}</li>" for s in steps(self.window_))
        shown = "<br>".join(colours())
        self.text.setText(f"<ol style='margin-left:-20px'>{items}</ol><p><b>In the view</b><br>{shown}</p>")

    # --- when it shows ---------------------------------------------------------------------
    def wanted(self) -> bool:
        """Not engaged, and the first start or nothing connected (and not dismissed). Never over
        a greyed view: what it says there (loading, stopped) matters more."""
        if self.dismissed or self.view.greyed:
            return False
        c = self.window_.controller
        if c is None:
            return self.first_start
        status = c.status()
        if status.engaged:
            return False
        return self.first_start or not live_devices(c)

    def update_shown(self) -> None:
        want = self.wanted()
        if want and not self.isVisible():
            self.settings.first_run_seen = True  # saved with the window's other settings
            self.place()
            self.show()
            self.raise_()
        elif not want and self.isVisible():
            self.hide()

    def dismiss(self) -> None:
        self.dismissed = True
        self.settings.first_run_seen = True
        self.hide()

    def place(self) -> None:
        """Top left of the view, as wide as fits (the arm stays visible on its right)."""
        width = max(200, min(MAX_WIDTH, self.view.width() - 2 * MARGIN))
        # The wrapped text's height for that width (adjustSize would size it for one long line).
        height = self.layout().totalHeightForWidth(width)
        self.setFixedSize(width, min(height, max(120, self.view.height() - 2 * MARGIN)))
        self.move(MARGIN, MARGIN)


class _ResizeFollower(QObject):
    """Calls `on_resize` whenever the view changes size."""

    def __init__(self, view, on_resize):
        super().__init__(view)
        self.on_resize = on_resize
        view.installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:
        if event.type() == QEvent.Type.Resize:
            self.on_resize()
        return False
