"""The main window's controls: the toolbar (robot, view, engage, E-stop, …) and what they do.

Every action asks the pipeline through a typed request and shows the answer when it comes; none
waits for the pipeline's process or raises when it is gone (ui/pipeline_calls.py). What the
Engage action and the E-stop button show comes from the pipeline (ui/window_state.py), so a
click changes them only once the pipeline has acted on it.

The toolbar's combo boxes take no keyboard focus: a profile chosen with the mouse must not
leave the Robot box holding the keys meant for the virtual controller (the input guard keeps
them away from any combo box that has the focus anyway).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QComboBox, QLabel, QToolBar

from telesim_gui.core.config.registry import list_profiles
from telesim_gui.core.teleop.commands import CalibrateOrigin, GoHome
from telesim_gui.core.teleop.requests import Post, ResetCubes, SetEngaged
from telesim_gui.render import camera
from telesim_gui.ui.estop_button import EStopButton
from telesim_gui.ui.first_run_overlay import FirstRunOverlay
from telesim_gui.ui.key_help import KeyHelp
from telesim_gui.ui.pipeline_calls import estop_latched, gone, submit
from telesim_gui.ui.robot_switch import RobotSwitch

NO_ROBOT = "none"  # the Robot box before a profile opened, or when the one asked for is invalid


def add_action(window, text: str, keys, slot, *, checkable=False, tip="") -> QAction:
    keys = list(keys) if isinstance(keys, list | tuple) else [keys]
    action = QAction(text, window)
    action.setShortcuts([QKeySequence(k) for k in keys])
    action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
    action.setCheckable(checkable)
    action.setToolTip(f"{tip or text} ({', '.join(keys)})")
    action.triggered.connect(slot)
    window.addAction(action)  # shortcuts work wherever the focus is in the window
    return action


def _combo(name: str) -> QComboBox:
    box = QComboBox()
    box.setObjectName(name)
    box.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # opened with the mouse; the keys stay with the view
    return box


class WindowControls:
    def __init__(self, window):
        """Built once the window's twin view and settings exist (before its docks)."""
        self.window = window
        self.robot_switch = RobotSwitch(window)
        self.key_help: KeyHelp | None = None  # made on the first F1
        self.toolbar = self._build()
        # What to press first, over the twin view (the view is built before the controls).
        window.first_run = FirstRunOverlay(window.twin_view, window)

    def say(self, text: str, ms: int = 4000) -> None:
        self.window.statusBar().showMessage(text, ms)

    # --- building ----------------------------------------------------------------------------
    def _build(self) -> QToolBar:
        w = self.window
        bar = QToolBar("Controls")
        bar.setObjectName("controls-toolbar")
        w.addToolBar(bar)
        bar.addWidget(QLabel(" Robot "))
        w.profile_box = _combo("profile-box")
        for entry in list_profiles():
            for variant in (None, *entry.variants):
                label = entry.name if variant is None else f"{entry.name}:{variant}"
                w.profile_box.addItem(label, label)
        w.profile_box.setPlaceholderText(NO_ROBOT)
        w.profile_box.setCurrentIndex(-1)  # names no robot until one has opened (show_profile)
        w.profile_box.activated.connect(lambda i: self.choose_profile(w.profile_box.itemData(i)))
        bar.addWidget(w.profile_box)
        bar.addWidget(QLabel("  View "))
        w.view_box = _combo("view-box")
        for name in camera.PRESETS:
            w.view_box.addItem(name)
        w.view_box.currentTextChanged.connect(w.set_view)
        bar.addWidget(w.view_box)
        bar.addSeparator()
        w.engage_action = add_action(w, "Engage", "E", self.engage_toggled, checkable=True,
                                     tip="Engage the clutch: the hand drives the arm")
        bar.addAction(w.engage_action)
        w.calibrate_action = add_action(w, "Calibrate origin", "C", self.calibrate_origin,
                                        tip="Re-centre the hand on the gripper")
        bar.addAction(w.calibrate_action)
        w.home_action = add_action(w, "Home", "H", self.go_home, tip="Drive the arm home at the caps")
        bar.addAction(w.home_action)
        w.reset_action = add_action(w, "Reset cubes", "R", w.reset_cubes)
        bar.addAction(w.reset_action)
        bar.addSeparator()
        w.estop_button = EStopButton()
        w.estop_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # a click stops; it keeps no keys
        w.estop_button.clicked.connect(self.trigger_estop)
        bar.addWidget(w.estop_button)
        # Space and Esc also reach the E-stop where a focused field would take them first
        # (ui/input_guard_filter.py): Esc everywhere, Space everywhere but in text.
        w.estop_action = add_action(w, "E-stop", ["Space", "Esc"], self.trigger_estop,
                                    tip="Stop every output at once")
        w.reset_estop_action = add_action(w, "Reset E-stop", "Ctrl+R", self.reset_estop)
        bar.addAction(w.reset_estop_action)
        bar.addSeparator()
        w.limits_action = add_action(w, "Safety limits…", "Ctrl+L", w.edit_limits,
                                     tip="Edit and save the robot's safety limits")
        bar.addAction(w.limits_action)
        w.second_view_action = add_action(w, "Second view", "V", w.toggle_second_view, checkable=True,
                                          tip="Show the bird's-eye view beside the main one")
        bar.addAction(w.second_view_action)
        w.key_help_action = add_action(w, "Keyboard help", ["F1", "?"], self.toggle_key_help,
                                       tip="List every key of the window")
        return bar

    def toggle_key_help(self) -> None:
        if self.key_help is None:
            self.key_help = KeyHelp(self.window)
        self.key_help.toggle()

    # --- the robot ---------------------------------------------------------------------------
    def choose_profile(self, label: str) -> None:
        """The Robot box chose `label`: open it, after asking while a device is live and offering
        to save the docks' unsaved edits (ui/robot_switch.py)."""
        w = self.window
        self.show_profile(self.robot_switch.current())  # the box names what is open until the switch
        self.robot_switch.request(label)
        w.twin_view.setFocus()

    def show_profile(self, label: str | None) -> None:
        """The box names `label`; None: no robot is open (the problems page, or none yet)."""
        box = self.window.profile_box
        if label is None:
            box.setPlaceholderText(NO_ROBOT)
            box.setCurrentIndex(-1)
            return
        index = box.findData(label)
        if index < 0:
            box.addItem(label, label)
            index = box.count() - 1
        box.setCurrentIndex(index)

    def show_invalid(self, ref: str) -> None:
        """`ref` could not be opened: the box claims no robot, it names the one with problems."""
        box = self.window.profile_box
        box.setCurrentIndex(-1)
        box.setPlaceholderText(f"{ref} (invalid)")

    # --- engage and E-stop -------------------------------------------------------------------
    def engage_toggled(self, on: bool) -> None:
        w = self.window
        w.state_mirror.show_engage()  # back on the pipeline's state; it follows the pipeline
        c = w.controller
        if c is None:
            return
        if on and gone(c):
            self.say("The pipeline's process stopped: restart it first (the banner over the view)", 6000)
            return
        if on and estop_latched(c):
            self.say("E-stop is latched: reset it (Ctrl+R) before engaging")
            return
        submit(c, SetEngaged(on),
               lambda _v: self.say("Engaged: the hand drives the arm" if on else "Disengaged: the arm holds", 3000),
               lambda message: self.say(f"Not {'engaged' if on else 'disengaged'}: {message}", 6000))

    def trigger_estop(self) -> None:
        w = self.window
        c = w.controller
        if c is None:
            return
        c.trip_estop("E-stop pressed in the window")  # first, and on a path no request delays
        submit(c, SetEngaged(False))  # after a reset, nothing moves until a fresh engage
        w.state_mirror.refresh()
        self.say("E-STOP: every output stopped. Ctrl+R resets.", 10_000)

    def reset_estop(self) -> None:
        w = self.window
        c = w.controller
        if c is None or not estop_latched(c):
            return
        if gone(c):
            self.say("The pipeline's process stopped: restart it first; the E-stop stays latched", 6000)
            return
        self.say("Resetting the E-stop…", 4000)
        c.reset_estop().then(lambda _v: self.say("E-stop reset: engage again to move", 4000),
                             lambda message: self.say(f"E-stop not reset: {message}", 8000))

    # --- motions -----------------------------------------------------------------------------
    def calibrate_origin(self) -> None:
        c = self.window.controller
        if c is not None:
            self._disengage_then(c, CalibrateOrigin(), ("Origin re-centred on the gripper: engage again", 3000),
                                 "Not re-centred")

    def go_home(self) -> None:
        c = self.window.controller
        if c is None:
            return
        if estop_latched(c):
            self.say("E-stop is latched: reset it (Ctrl+R) first")
            return
        self._disengage_then(c, GoHome(), ("Driving home", 2000), "Not driving home")

    def _disengage_then(self, c, command, done: tuple[str, int], refused: str) -> None:
        """A motion of the pipeline's own. The window's gate closes first: after it, the
        operator's device moves the arm again only on a deliberate fresh engage."""
        submit(c, SetEngaged(False))
        submit(c, Post(command), lambda _v: self.say(*done), lambda message: self.say(f"{refused}: {message}", 6000))

    def reset_cubes(self) -> None:
        c = self.window.controller
        if c is not None:
            submit(c, ResetCubes(), lambda _v: self.say("Cubes reset", 2000),
                   lambda message: self.say(f"Cubes not reset: {message}", 6000))
