"""The twin view's mouse: orbit, pan, zoom move the renderer's camera; Ctrl+drag picks world points."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QWheelEvent
from PySide6.QtTest import QTest

from telesim_gui.render.camera import MIN_DISTANCE, CameraView, pixel_to_ray
from telesim_gui.ui.twin_view import TwinView

W, H = 320, 240
START = CameraView((0.0, 0.3, -0.04), 1.2, 30.0, -35.0, fov=50.0)


class FakeRenderer:
    """RendererProcess's camera and frame calls, without a process: one fixed picture."""

    def __init__(self):
        self.views = {"main": START, "second": START}
        self.sent: list[tuple[str, CameraView]] = []
        self.polled: set[str] = set()
        self.image = np.random.default_rng(1).integers(0, 255, (H, W, 3), dtype=np.uint8)

    def camera(self, which="main"):
        return self.views[which]

    def set_camera(self, view, which="main"):
        self.views[which] = view
        self.sent.append((which, view))
        return len(self.sent)

    def latest_frame(self, newer_than=0, which="main"):
        self.polled.add(which)
        return (1, self.image.copy()) if newer_than < 1 else None


@pytest.fixture
def view(qtbot):
    widget = TwinView()
    qtbot.addWidget(widget)
    widget.resize(W, H)  # the picture fills the widget exactly: widget pixels are image pixels
    renderer = FakeRenderer()
    widget.attach(renderer)
    widget.show()
    qtbot.waitUntil(lambda: widget.has_frame, timeout=2000)
    return widget, renderer


def _drag(widget, button, start, end, modifier=Qt.KeyboardModifier.NoModifier, steps=4):
    QTest.mousePress(widget, button, modifier, start)
    for i in range(1, steps + 1):
        QTest.mouseMove(widget, start + (end - start) * i / steps)
    QTest.mouseRelease(widget, button, modifier, end)


def test_left_drag_orbits_about_the_target(view, qtbot):
    widget, renderer = view
    seen = []
    widget.camera_changed.connect(seen.append)
    _drag(widget, Qt.MouseButton.LeftButton, QPoint(100, 100), QPoint(160, 80))
    now = renderer.camera()
    assert seen and seen[-1] == now and renderer.sent[-1] == ("main", now)
    assert now.yaw != START.yaw and now.pitch != START.pitch
    assert (now.target, now.distance) == (START.target, START.distance)


@pytest.mark.parametrize("button", [Qt.MouseButton.RightButton, Qt.MouseButton.MiddleButton])
def test_right_or_middle_drag_pans(view, button):
    widget, renderer = view
    _drag(widget, button, QPoint(100, 100), QPoint(150, 130))
    now = renderer.camera()
    assert now.target != START.target
    assert (now.distance, now.yaw, now.pitch) == (START.distance, START.yaw, START.pitch)


def test_wheel_zooms_in_and_stops_at_the_closest_distance(view):
    widget, renderer = view

    def wheel(notches: int) -> None:  # QTest has no wheel helper
        centre = QPointF(W / 2, H / 2)
        event = QWheelEvent(centre, widget.mapToGlobal(centre), QPoint(0, 0), QPoint(0, 120 * notches),
                            Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
        widget.wheelEvent(event)

    wheel(1)
    assert renderer.camera().distance == pytest.approx(START.distance * 0.85)
    wheel(-2)
    assert renderer.camera().distance > START.distance
    wheel(60)
    assert renderer.camera().distance == MIN_DISTANCE


def test_ctrl_drag_reports_world_points_and_leaves_the_camera_alone(view):
    widget, renderer = view
    started, moved, finished = [], [], []
    widget.target_drag_started.connect(started.append)
    widget.target_dragged.connect(moved.append)
    widget.target_drag_finished.connect(finished.append)
    ctrl = Qt.KeyboardModifier.ControlModifier
    _drag(widget, Qt.MouseButton.LeftButton, QPoint(W // 2, H // 2), QPoint(W // 2 + 60, H // 2), ctrl)
    assert renderer.sent == [] and renderer.camera() == START
    assert len(started) == 1 and len(moved) >= 3 and len(finished) == 1
    # The press at the centre of the picture lands on the camera's target.
    assert started[0] == pytest.approx(START.target, abs=1e-4)
    assert all(p[2] == pytest.approx(START.target[2]) for p in moved)  # on the horizontal plane
    assert finished[0] == pytest.approx(moved[-1])
    # Dragging right moves the point to the camera's right, as seen in the picture.
    origin, direction = pixel_to_ray(START, W, H, W / 2 + 60, H / 2)
    expected = origin + direction * (START.target[2] - origin[2]) / direction[2]
    assert finished[0] == pytest.approx(expected, abs=1e-4)


def test_drag_height_sets_the_plane_ctrl_drag_moves_on(view):
    widget, _ = view
    widget.set_drag_height(0.2)
    points = []
    widget.target_dragged.connect(points.append)
    _drag(widget, Qt.MouseButton.LeftButton, QPoint(150, 120), QPoint(170, 140), Qt.KeyboardModifier.ControlModifier)
    assert points and all(p[2] == pytest.approx(0.2) for p in points)


def test_set_view_sends_the_camera_and_says_so(view):
    widget, renderer = view
    seen = []
    widget.camera_changed.connect(seen.append)
    new = CameraView((0.1, 0.2, 0.0), 0.9, -60.0, -90.0)
    widget.set_view(new)
    assert renderer.sent == [("main", new)] and seen == [new] and widget.view == new


def test_a_view_attached_to_the_second_ring_moves_the_second_camera(qtbot):
    widget = TwinView()
    qtbot.addWidget(widget)
    widget.resize(W, H)
    renderer = FakeRenderer()
    widget.attach(renderer, which="second")
    widget.show()
    qtbot.waitUntil(lambda: widget.has_frame, timeout=2000)
    assert renderer.polled == {"second"}
    _drag(widget, Qt.MouseButton.LeftButton, QPoint(100, 100), QPoint(140, 100))
    assert {which for which, _ in renderer.sent} == {"second"}
    assert renderer.camera("main") == START and renderer.camera("second") != START


def test_dragging_turns_the_real_renderers_picture(qtbot):
    from telesim_gui.render.process import RendererProcess

    with RendererProcess("ur3_t42", 160, 120, prefer="tiny", on_change_only=True) as renderer:
        assert renderer.wait_ready(60), renderer.error
        widget = TwinView()
        qtbot.addWidget(widget)
        widget.resize(W, H)
        widget.attach(renderer)
        widget.show()
        qtbot.waitUntil(lambda: widget.has_frame, timeout=10_000)
        _, before = renderer.latest_frame()
        _drag(widget, Qt.MouseButton.LeftButton, QPoint(100, 100), QPoint(220, 100))
        got = renderer.wait_frame(renderer.set_camera(renderer.camera()), timeout=10)
        assert got is not None
        changed = (np.abs(got[1].astype(np.int16) - before).max(axis=2) > 24).mean()
        assert changed > 0.1
        widget.detach()
