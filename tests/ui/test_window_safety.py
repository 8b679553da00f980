"""The hazards a lab safety officer found in the window, one test each, on a real window with a
real pipeline process: keys meant for the virtual controller changing the profile or the view,
the wheel editing live safety values, Space not tripping the E-stop from a number field, the
status bar hiding a hold, the Engage action disagreeing with the pipeline, a switch away from a
live device without asking, a pipeline process that dies or hangs under the window, and the
autopilot driving a real robot (the stand-in robot controller on loopback UDP) from one click."""

from __future__ import annotations

import contextlib
import os
import signal

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QAbstractSpinBox, QApplication, QComboBox, QWidget

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.udp.udp_robot_standin import UdpRobotStandIn
from telesim_gui.core.teleop.requests import SetEngaged
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.pipeline_calls import estop_latched
from tests.ui.windows import window_in_own_folders

from .dialogs import answer, question


@pytest.fixture(scope="module")
def shared_window(qapp, tmp_path_factory):
    """One window for the module (each costs seconds to start), in user folders of its own."""
    with window_in_own_folders(tmp_path_factory, offer_recovery=False) as (win, base):
        yield win


@pytest.fixture
def window(qtbot, shared_window):
    """The shared window, active, its pipeline running, the E-stop clear and disengaged."""
    win = shared_window
    win.show()
    qtbot.waitExposed(win)
    win.windowHandle().requestActivate()
    qtbot.waitUntil(win.isActiveWindow, timeout=5000)
    assert win.controller.wait_ready(120), win.controller.error
    if estop_latched(win.controller):
        win.reset_estop()
        qtbot.waitUntil(lambda: not estop_latched(win.controller), timeout=10_000)
    win.controller.set_engaged(False)
    qtbot.waitUntil(lambda: win.controller.snapshot is not None and not win.engage_action.isChecked(), timeout=10_000)
    return win


def hand(win) -> np.ndarray:
    pose = win.controller.virtual.pose()
    return np.asarray(pose[0], float)


def press(qtbot, widget: QWidget, key) -> None:
    """A key as the keyboard delivers it: to the widget that has the focus."""
    widget.setFocus()
    qtbot.waitUntil(lambda: QApplication.focusWidget() in (widget, widget.focusProxy()), timeout=2000)
    qtbot.keyClick(QApplication.focusWidget(), key)


def wheel(widget: QWidget, notches: int = 1) -> bool:
    """A wheel turn over the middle of `widget`, to the child under the pointer; whether that
    child (or the box it is part of) kept the event. Sent events are not handed on to parents
    as the mouse's own are (Qt propagates only spontaneous wheel events), so a test sees the
    "ignored: parent, your turn" itself: an ignored event is what lets the table scroll."""
    pos = QPointF(widget.width() / 2, widget.height() / 2)
    child = widget.childAt(pos.toPoint()) or widget
    kept = False
    for target in (child, widget) if child is not widget else (widget,):
        local = QPointF(target.mapFrom(widget, pos.toPoint()))
        event = QWheelEvent(local, QPointF(target.mapToGlobal(local.toPoint())), QPoint(0, 0),
                            QPoint(0, 120 * notches), Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                            Qt.ScrollPhase.NoScrollPhase, False)
        QApplication.sendEvent(target, event)
        kept = kept or event.isAccepted()
    return kept


def test_the_virtual_controllers_keys_move_the_hand_whatever_toolbar_widget_has_focus(qtbot, window):
    toolbar = window.controls.toolbar
    # The boxes and the E-stop button take no focus now, but a program (or Tab, once) may give it
    # them: each is given the focus, and so is any other toolbar widget that would take it.
    named = [window.profile_box, window.view_box, window.estop_button]
    widgets = named + [w for w in toolbar.findChildren(QWidget)
                       if w.isVisible() and w.focusPolicy() != Qt.FocusPolicy.NoFocus and w not in named]
    profile, view, source = window.profile_box.currentText(), window.view_box.currentText(), window.controller.source_name
    for widget in widgets:
        before = hand(window)
        for key in (Qt.Key.Key_Up, Qt.Key.Key_Up, Qt.Key.Key_PageUp, Qt.Key.Key_Down, Qt.Key.Key_B):
            press(qtbot, widget, key)
            assert window.profile_box.currentText() == profile and window.session.loaded.label == profile
            assert window.view_box.currentText() == view
        # Up, Up, Down: one 5 mm step forward; Page Up: 5 mm up. The hand moved, nothing else did.
        qtbot.waitUntil(lambda before=before: np.allclose(hand(window) - before, (0.005, 0, 0.005), atol=1e-4),
                        timeout=5000)
        assert window.controller.source_name == source, widget
    # A click in the view takes the keys back from whatever had them.
    window.docks.panels["safety"].speed_scale.setFocus()
    qtbot.mouseClick(window.twin_view, Qt.MouseButton.LeftButton, pos=window.twin_view.rect().center())
    assert window.twin_view.hasFocus()


def test_the_wheel_changes_no_live_value_and_scrolls_the_plane_table(qtbot, window):
    safety, gripper = window.docks.panels["safety"], window.docks.panels["gripper"]
    c = window.controller
    while len(c.loaded.profile.safety.planes) < 7:  # enough rows for the table to scroll
        count = len(c.loaded.profile.safety.planes)
        assert safety.add_plane()
        qtbot.waitUntil(lambda count=count: len(c.loaded.profile.safety.planes) > count, timeout=10_000)
    qtbot.waitUntil(lambda: safety.planes.rowCount() == len(c.limits.profile.safety.planes), timeout=5000)
    window.docks.docks["safety"].raise_()
    qtbot.waitUntil(lambda: safety.planes.verticalScrollBar().maximum() > 0, timeout=5000)
    qtbot.wait(200)  # the editors of the tables rebuilt on the way are deleted by now
    profile = window.controller.limits.profile
    boxes = safety.findChildren(QAbstractSpinBox)
    values = {box: box.value() for box in boxes}
    for box in boxes:  # the plane table's cells, the margin, the caps, the workspace
        assert not wheel(box, 1) and not wheel(box, -3), box.objectName()  # handed on, not kept
    # Handed on, the wheel reaches the table, which scrolls.
    scroll = safety.planes.verticalScrollBar()
    scroll.setValue(0)
    wheel(safety.planes.viewport(), -2)
    assert scroll.value() > 0
    window.docks.docks["gripper"].raise_()
    gripper_boxes = gripper.findChildren(QAbstractSpinBox)
    gripper_values = {box: box.value() for box in gripper_boxes}
    for box in gripper_boxes:
        assert not wheel(box, 2), box.objectName()
    combos = window.findChildren(QComboBox)
    choices = {combo: combo.currentIndex() for combo in combos}
    for combo in combos:  # the Robot and View boxes, the Connection panel's lists
        assert not wheel(combo, -1), combo.objectName()
    qtbot.wait(300)  # anything queued by an edit would have reached the model by now
    assert window.controller.limits.profile == profile
    assert {box: box.value() for box in boxes} == values
    assert {box: box.value() for box in gripper_boxes} == gripper_values
    assert {combo: combo.currentIndex() for combo in combos} == choices
    assert window.session.loaded.label == "ur3_t42"
    window.docks.docks["safety"].raise_()


def test_space_and_esc_trip_the_estop_from_a_number_field_and_space_types_in_text(qtbot, window):
    c = window.controller
    safety = window.docks.panels["safety"]
    for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape):
        press(qtbot, safety.speed_scale, key)
        assert estop_latched(c), key
        qtbot.waitUntil(lambda: window.estop_button.text() == "E-STOP LATCHED" and c.status().estopped, timeout=5000)
        assert window.state_label.text().startswith("E-STOP LATCHED")
        window.reset_estop_action.trigger()
        qtbot.waitUntil(lambda: not estop_latched(c) and window.estop_button.text() == "E-STOP", timeout=10_000)
    # A checkbox in the plane table: Space stops, and the live plane stays on.
    enabled = safety.planes.cell(0, 0)
    press(qtbot, enabled, Qt.Key.Key_Space)
    assert estop_latched(c) and enabled.isChecked() and c.limits.profile.safety.planes[0].enabled
    window.reset_estop_action.trigger()
    qtbot.waitUntil(lambda: not estop_latched(c), timeout=10_000)
    # Where a person types text (a note), Space is a space.
    window.docks.docks["study"].raise_()
    note = window.study_link.panel.note_edit
    note.setEnabled(True)
    note.show()  # as N shows it
    note.clear()
    note.setFocus()
    qtbot.waitUntil(note.hasFocus)
    qtbot.keyClicks(note, "a b")
    assert note.text() == "a b" and not estop_latched(c)
    qtbot.keyClick(note, Qt.Key.Key_Left)  # the arrows move the cursor, not the hand
    qtbot.keyClicks(note, "c")
    assert note.text() == "a cb"
    note.clear()
    note.hide()
    window.docks.docks["safety"].raise_()


def test_window_keys_work_from_a_number_field(qtbot, window):
    """E (engage) in a number box engages, as anywhere in the window: a number has no letters."""
    press(qtbot, window.docks.panels["safety"].joint_margin, Qt.Key.Key_E)
    qtbot.waitUntil(lambda: window.engage_action.isChecked() and window.controller.status().operator_enabled,
                    timeout=5000)
    before = hand(window)
    press(qtbot, window.docks.panels["safety"].joint_margin, Qt.Key.Key_PageUp)  # not a step of the box
    qtbot.waitUntil(lambda: hand(window)[2] > before[2] + 0.004, timeout=5000)


def test_the_status_bar_shows_a_hold_at_a_plane_while_engaged(qtbot, window):
    c = window.controller
    window.twin_view.setFocus()
    window.engage_action.trigger()
    qtbot.waitUntil(lambda: c.status().engaged and window.state_label.text() == "ENGAGED", timeout=10_000)
    tcp_z = window.session.tcp_pose()[0][2]
    assert c.limits.add_plane("guard", (0.0, 0.0, tcp_z - 0.012), (0.0, 0.0, 1.0), slow_band=0.0)
    qtbot.waitUntil(lambda: any(p.name == "guard" for p in c.loaded.profile.safety.planes)
                    and "new limits" not in c.status().hold_reason, timeout=10_000)
    if not c.status().engaged:  # braking for the new limits let the clutch go: a fresh engage
        if window.engage_action.isChecked():
            window.engage_action.trigger()  # off first: an engage held all along is no fresh press
            qtbot.waitUntil(lambda: not window.engage_action.isChecked(), timeout=5000)
        window.engage_action.trigger()
    qtbot.waitUntil(lambda: c.status().engaged, timeout=10_000)  # tracking, with the plane in force

    def held_at_the_plane() -> bool:
        st, text = c.status(), window.state_label.text()
        return st.engaged and "guard" in st.hold_reason and text == f"HOLD: {st.hold_reason}"

    for _ in range(12):  # 6 cm down in 5 mm steps, at a person's pace: through the plane
        qtbot.keyClick(window.twin_view, Qt.Key.Key_PageDown)
        qtbot.wait(40)
        if held_at_the_plane():
            break
    qtbot.waitUntil(held_at_the_plane, timeout=5000)
    assert "safety plane 'guard'" in window.state_label.text()


def test_the_engage_action_follows_what_the_pipeline_publishes(qtbot, window):
    c = window.controller
    # Engaged from elsewhere (not the action): the action turns on with the pipeline's gate.
    c.submit(SetEngaged(True))
    qtbot.waitUntil(lambda: c.status().operator_enabled and window.engage_action.isChecked(), timeout=5000)
    # A click that the pipeline refuses to act on (the E-stop is latched) leaves it as published.
    window.trigger_estop()  # the pipeline closes its gate on a trip
    qtbot.waitUntil(lambda: not c.status().operator_enabled and not window.engage_action.isChecked(), timeout=5000)
    window.engage_action.trigger()  # toggles it on locally, for a moment
    assert not window.engage_action.isChecked()
    assert "E-stop is latched" in window.statusBar().currentMessage()
    assert window.estop_button.text() == "E-STOP LATCHED"
    qtbot.wait(200)
    assert not c.status().operator_enabled and not window.engage_action.isChecked()


def test_switching_the_robot_while_a_source_is_live_asks_first(qtbot, window):
    c = window.controller
    panel = window.docks.panels["connection"]
    panel.sources.choose("script")
    panel.connect_source()  # asked, not waited for: the answer comes through the event loop
    assert "connecting…" in panel.source_state.text() and not panel.connect_button.isEnabled()
    qtbot.waitUntil(lambda: c.source_name.startswith("script") and panel.connect_button.isEnabled(), timeout=10_000)
    index = window.profile_box.findData("baxter")
    window.profile_box.activated.emit(index)  # chosen with the mouse
    assert window.session.loaded.label == "ur3_t42" and window.profile_box.currentText() == "ur3_t42"
    text = answer(qtbot, window, yes=False)
    assert "baxter" in text and "script" in text
    assert window.session.loaded.label == "ur3_t42" and window.controller is c
    qtbot.waitUntil(window.twin_view.hasFocus, timeout=5000)  # the keys are the view's again, not the box's
    # The source, too: another one while the script drives is asked for.
    panel.sources.choose("virtual")
    panel.sources.choose("script")
    panel.connect_source()
    box = question(panel)
    assert box is not None
    # Esc while a question is up: the E-stop trips, and the question is answered No.
    box.activateWindow()
    qtbot.waitUntil(box.isActiveWindow, timeout=5000)
    qtbot.keyClick(QApplication.focusWidget() or box, Qt.Key.Key_Escape)
    assert estop_latched(c)
    qtbot.waitUntil(lambda: question(panel) is None, timeout=5000)
    assert c.source_name.startswith("script")
    panel.disconnect_source()  # back to the virtual controller needs no question
    qtbot.waitUntil(lambda: c.source_is_virtual, timeout=10_000)
    assert question(window) is None and question(panel) is None


# --- the pipeline's process stops, and the autopilot on a real robot ----------------------------


@pytest.fixture
def robot():
    """The stand-in robot controller on loopback UDP (no robot can run here)."""
    loaded = load_profile("ur3_t42", deep=False)
    with TwinWorld(loaded.profile, loaded.urdf_path) as world:
        home = ArmKinematics(world).home
    with UdpRobotStandIn(home) as standin:
        yield standin


@pytest.fixture
def own_window(qtbot):
    """A window of its own: these tests stop its pipeline's process."""
    win = MainWindow(robot="ur3_t42", remember=False, offer_recovery=False)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    win.windowHandle().requestActivate()
    qtbot.waitUntil(win.isActiveWindow, timeout=5000)
    assert win.controller.wait_ready(120), win.controller.error
    yield win
    win.close()


def connect_robot(qtbot, win, robot) -> None:
    host, port = robot.address
    win.docks.panels["connection"].use("output", f"udp-robot://{host}:{port}")
    c = win.controller
    qtbot.waitUntil(lambda: c.robot_spec.startswith("udp-robot") and not c.robot_output.simulated
                    and c.robot_output.reported_joints() is not None, timeout=20_000)


def every_control(qtbot, win) -> None:
    """What a person tries when the arm stops answering: each key and button of the window."""
    panel = win.docks.panels["connection"]
    win.estop_button.click()
    for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape, Qt.Key.Key_E, Qt.Key.Key_H, Qt.Key.Key_C, Qt.Key.Key_R,
                Qt.Key.Key_Up, Qt.Key.Key_PageDown, Qt.Key.Key_G, Qt.Key.Key_BracketLeft):
        press(qtbot, win.twin_view, key)
    qtbot.keyClick(win.twin_view, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    win.engage_action.trigger()
    win.reset_estop_action.trigger()
    panel.sources.choose("script")
    panel.connect_source()
    panel.disconnect_source()
    panel.use("gripper", "sim")
    panel.robot_row.connect()
    win.recordings.record_action.trigger()
    win.recordings.record_action.trigger()
    win.study_link.panel.autopilot_button.click()
    win.controller.limits.set_speed_scale(0.5)  # a live edit, as the (disabled) Safety dock would
    win.twin_view.target_drag_started.emit((0.3, 0.0, 0.2))
    win.twin_view.target_dragged.emit((0.31, 0.0, 0.2))
    qtbot.wait(300)


def test_a_killed_pipeline_latches_the_estop_and_restarts_latched(qtbot, own_window, robot):
    win = own_window
    c = win.controller
    connect_robot(qtbot, win, robot)
    pid = c.pid
    with qtbot.captureExceptions() as exceptions:
        os.kill(pid, signal.SIGKILL)
        qtbot.waitUntil(lambda: win.banner.isVisible(), timeout=10_000)
        assert win.banner.text.text().startswith("The pipeline's process stopped: ")
        assert "Restart the pipeline" in win.banner.text.text() and win.banner.restart_button.isEnabled()
        assert estop_latched(c)
        qtbot.waitUntil(lambda: win.estop_button.text() == "E-STOP LATCHED"
                        and win.state_label.text() == "PIPELINE STOPPED — E-STOP LATCHED", timeout=5000)
        assert win.twin_view.greyed and "pipeline's process stopped" in win.twin_view.faults["pipeline"]
        panel = win.docks.panels["connection"]
        qtbot.waitUntil(lambda: "stopped" in panel.robot_row.state.text() and "stopped" in panel.gripper_row.state.text(),
                        timeout=5000)
        assert not win.docks.panels["safety"].isEnabled() and not win.docks.panels["gripper"].isEnabled()
        assert not panel.connect_button.isEnabled() and not panel.use_output_button.isEnabled()
        every_control(qtbot, win)
        assert estop_latched(c) and not win.engage_action.isChecked() and win.controller is c
    assert not exceptions, exceptions
    # Restart: a new process, the robot connected again, the E-stop still latched.
    win.banner.restart_button.click()
    qtbot.waitUntil(lambda: c.health == "running" and not win.banner.isVisible(), timeout=120_000)
    assert c.pid != pid and c.restarts == 1
    assert not win.twin_view.faults.get("pipeline") and win.docks.panels["safety"].isEnabled()
    qtbot.waitUntil(lambda: c.robot_spec.startswith("udp-robot"), timeout=20_000)
    assert estop_latched(c) and win.estop_button.text() == "E-STOP LATCHED"
    win.engage_action.trigger()  # nothing moves until the E-stop is reset
    assert "E-stop is latched" in win.statusBar().currentMessage()
    win.reset_estop_action.trigger()
    qtbot.waitUntil(lambda: not estop_latched(c) and win.estop_button.text() == "E-STOP", timeout=15_000)
    win.engage_action.trigger()
    qtbot.waitUntil(lambda: win.engage_action.isChecked() and c.status().operator_enabled, timeout=10_000)


def test_a_hung_pipeline_is_said_and_replaced(qtbot, own_window):
    win = own_window
    c = win.controller
    pid = c.pid
    with qtbot.captureExceptions() as exceptions:
        os.kill(pid, signal.SIGSTOP)
        try:
            qtbot.waitUntil(lambda: win.banner.isVisible(), timeout=10_000)
            assert "has not answered" in win.banner.text.text() and estop_latched(c)
            assert win.state_label.text() == "PIPELINE NOT ANSWERING — E-STOP LATCHED"
            every_control(qtbot, win)
            win.banner.restart_button.click()
        finally:
            with contextlib.suppress(ProcessLookupError):  # the restart killed it, as it should
                os.kill(pid, signal.SIGCONT)
        qtbot.waitUntil(lambda: c.health == "running" and not win.banner.isVisible(), timeout=120_000)
    assert not exceptions, exceptions
    assert c.pid != pid and estop_latched(c)


def test_the_autopilot_asks_before_it_drives_a_real_robot(qtbot, own_window, robot):
    win = own_window
    c = win.controller
    connect_robot(qtbot, win, robot)
    win.study_link.panel.autopilot_button.click()
    text = answer(qtbot, win, yes=False, name="confirm-autopilot")
    assert text.startswith("The autopilot will move the real robot") and "udp-robot" in text
    assert c.source_is_virtual and not win.study_link.panel.autopilot_button.isChecked()
    assert not c.status().operator_enabled
    win.study_link.panel.autopilot_button.click()
    answer(qtbot, win, yes=True, name="confirm-autopilot")
    qtbot.waitUntil(lambda: c.source_name.startswith("autopilot") and win.engage_action.isChecked(), timeout=20_000)
    assert win.study_link.panel.autopilot_button.isChecked()
    win.study_link.panel.autopilot_button.click()  # off: the virtual controller, disengaged
    qtbot.waitUntil(lambda: c.source_is_virtual and not win.engage_action.isChecked(), timeout=20_000)
