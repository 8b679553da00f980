"""The window on a 1366×768 laptop: it fits the screen, keeps the status bar and every dock in
sight, and every dock's labels, buttons, lists and tables can be read at their default width.

The offscreen platform has one 800×800 screen for the whole test session, so the screen the
window opens on is given here as the laptop's available area (window_geometry.available_geometry,
which the window asks); the real-window test (test_real_window.py) opens it on real 1366×768 and
1920×1080 X screens.
"""

from __future__ import annotations

import base64

import pytest
from PySide6.QtCore import QPoint, QRect, Qt
from PySide6.QtWidgets import (
    QAbstractButton,
    QAbstractItemView,
    QAbstractSpinBox,
    QApplication,
    QComboBox,
    QDockWidget,
    QLabel,
    QStyle,
    QStyleOptionComboBox,
    QWidget,
)

from telesim_gui.core.app_settings import AppSettings
from telesim_gui.ui import render_fit, window_geometry
from telesim_gui.ui.estop_button import EStopButton
from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.panels.widgets import ElidedLabel

LAPTOP = QRect(0, 0, 1366, 768)
DOCKS = ("connection", "pipeline", "safety", "gripper", "study", "plots")


def _settle(app, ms: int = 600) -> None:
    from PySide6.QtCore import QElapsedTimer

    clock = QElapsedTimer()
    clock.start()
    while clock.elapsed() < ms:
        app.processEvents()


@pytest.fixture(scope="module")
def laptop(qapp, tmp_path_factory):
    """One window opened on a 1366×768 screen, its panels attached and laid out."""
    with pytest.MonkeyPatch.context() as mp:
        # Module-scoped: the suite's per-test user folders are not set up yet, so our own.
        for name in ("CACHE", "CONFIG", "DATA"):
            mp.setenv(f"TELESIM_{name}_DIR", str(tmp_path_factory.mktemp(name.lower())))
        mp.setattr(window_geometry, "available_geometry", lambda _window: QRect(LAPTOP))
        win = MainWindow(robot="ur3_t42", remember=False)
        win.show()
        _settle(qapp, 1500)  # the frame is known, the docks' default sizes applied
        yield win
        win.close()
        _settle(qapp, 200)


def _raised(app, window, key: str) -> QDockWidget:
    dock = window.docks.docks[key]
    dock.raise_()
    _settle(app, 100)
    return dock


def test_the_window_fits_the_laptop_screen_with_status_bar_and_docks_inside(laptop, qapp):
    frame = laptop.frameGeometry()
    assert LAPTOP.contains(frame), f"window frame {frame} is not inside the screen {LAPTOP}"
    assert frame.width() >= LAPTOP.width() - 10 and frame.height() >= LAPTOP.height() - 10  # uses the screen
    inside = laptop.rect()
    bar = laptop.statusBar()
    assert bar.isVisible() and inside.contains(bar.geometry()), f"status bar at {bar.geometry()}"
    for key in DOCKS:
        dock = _raised(qapp, laptop, key)
        assert dock.isVisible(), f"the {key} dock is hidden"
        assert inside.contains(QRect(dock.mapTo(laptop, QPoint(0, 0)), dock.size())), f"the {key} dock sticks out"
    assert laptop.twin_view.width() >= 480 and laptop.twin_view.height() >= 360  # still the largest part


def test_the_status_bar_shows_its_words_whole_or_elided_with_a_tooltip(laptop, qtbot):
    qtbot.waitUntil(lambda: laptop.renderer.wait_ready(0) and "starting" not in laptop.renderer_label.text(),
                    timeout=90_000)
    shown = laptop.renderer_label.text()
    laptop.renderer_label.setText("Renderer: " + "a very long description of the renderer " * 3)
    qtbot.wait(100)
    bar = laptop.statusBar()
    assert LAPTOP.contains(laptop.frameGeometry()), "a long status line widened the window past the screen"
    assert laptop.rect().contains(bar.geometry())
    for label in bar.findChildren(QLabel):
        if not label.isVisible() or not label.text():
            continue
        if isinstance(label, ElidedLabel):
            assert label.toolTip() == label.text()
            assert label.fontMetrics().horizontalAdvance(label.shown_text()) <= label.contentsRect().width()
        else:
            assert label.fontMetrics().horizontalAdvance(label.text()) <= label.contentsRect().width() + 1, label.text()
    laptop.renderer_label.setText(shown)


def _combo_field_width(combo: QComboBox) -> int:
    option = QStyleOptionComboBox()
    combo.initStyleOption(option)
    return combo.style().subControlRect(QStyle.ComplexControl.CC_ComboBox, option,
                                        QStyle.SubControl.SC_ComboBoxEditField, combo).width()


def _elided_with_tooltip(shown: str, widget: QWidget) -> bool:
    return bool(widget.toolTip()) and (shown.endswith("…") or isinstance(widget, QComboBox))


def _unreadable(widget: QWidget, dock: QDockWidget) -> str | None:
    """Why this widget's text cannot be read in place, or None."""
    metrics = widget.fontMetrics()
    if not isinstance(widget.parentWidget(), QAbstractItemView) and not _in_item_view(widget):
        left = widget.mapTo(dock, QPoint(0, 0)).x()
        if left < 0 or left + widget.width() > dock.width():
            return f"cut off at the dock's side (x {left}..{left + widget.width()} of {dock.width()})"
    if isinstance(widget, QLabel) and widget.text() and widget.textFormat() != Qt.TextFormat.RichText:
        room = widget.contentsRect()
        if widget.wordWrap():
            if widget.heightForWidth(room.width()) > room.height() + 2:
                return f"wrapped label '{widget.text()[:40]}' taller than its room"
        elif metrics.horizontalAdvance(widget.text()) > room.width() and not _elided_with_tooltip(widget.text(), widget):
            return f"label '{widget.text()}' is {metrics.horizontalAdvance(widget.text())} px in {room.width()}"
    if isinstance(widget, QAbstractButton) and widget.text():
        text = widget.text().replace("&", "")
        if metrics.horizontalAdvance(text) > widget.width() - 4 and not _elided_with_tooltip(text, widget):
            return f"button '{text}' is {metrics.horizontalAdvance(text)} px in {widget.width()}"
    if isinstance(widget, QComboBox) and widget.currentText():
        room = _combo_field_width(widget)
        if metrics.horizontalAdvance(widget.currentText()) > room and widget.currentText() not in widget.toolTip():
            return f"list box '{widget.currentText()}' elided without a tooltip"
    if isinstance(widget, QAbstractSpinBox):
        edit = widget.lineEdit()
        if metrics.horizontalAdvance(edit.text()) > edit.width():
            return f"number '{edit.text()}' wider than its box ({edit.width()} px)"
    return None


def _in_item_view(widget: QWidget) -> bool:
    """A table's cell editor: it scrolls with the table, which may scroll sideways."""
    parent = widget.parentWidget()
    while parent is not None:
        if isinstance(parent, QAbstractItemView):
            return True
        parent = parent.parentWidget()
    return False


def _header_problems(view: QAbstractItemView) -> list[str]:
    out = []
    header, model = view.horizontalHeader(), view.model()
    for col in range(model.columnCount()):
        text = str(model.headerData(col, Qt.Orientation.Horizontal) or "")
        if text and header.fontMetrics().horizontalAdvance(text) + 8 > header.sectionSize(col):
            out.append(f"{view.objectName()}: header '{text}' cut to {header.sectionSize(col)} px")
    return out


@pytest.mark.parametrize("key", DOCKS[:-1])  # the plots draw their own axes
def test_every_dock_is_readable_at_its_default_width(laptop, qapp, key):
    dock = _raised(qapp, laptop, key)
    problems = []
    for widget in dock.findChildren(QWidget):
        if not widget.isVisible() or widget.objectName() == "qt_spinbox_lineedit":
            continue
        why = _unreadable(widget, dock)
        if why:
            problems.append(f"{type(widget).__name__} {widget.objectName()!r}: {why}")
        if isinstance(widget, QAbstractItemView) and hasattr(widget, "horizontalHeader"):
            problems += _header_problems(widget)
    assert not problems, f"the {key} dock at {dock.width()} px:\n" + "\n".join(problems)


def test_the_plane_table_shows_its_headers_whole_and_three_rows(laptop, qapp):
    _raised(qapp, laptop, "safety")
    panel = laptop.docks.panels["safety"]
    table = panel.planes
    assert _header_problems(table) == []
    assert table.rowCount() == 2
    assert panel.add_plane()
    qapp.processEvents()
    _settle(qapp, 300)
    assert table.rowCount() == 3
    viewport = table.viewport().height()
    for row in range(3):  # the added plane too, without scrolling
        bottom = table.rowViewportPosition(row) + table.rowHeight(row)
        assert table.rowViewportPosition(row) >= 0 and bottom <= viewport, f"row {row} hidden ({bottom} > {viewport})"
    assert _header_problems(table) == []


def test_the_estop_button_keeps_its_size_when_latched(laptop, qapp):
    button = laptop.estop_button
    armed = button.size()
    opens = laptop.controls.toolbar.widgetForAction(laptop.recordings.open_action)
    assert opens is not None and opens.isVisible()
    button.show_latched(True)
    _settle(qapp, 200)
    try:
        assert button.size() == armed
        assert button.fontMetrics().horizontalAdvance(button.text()) < button.width()
        assert opens.isVisible(), "Open recording went into the toolbar's overflow"
    finally:
        button.show_latched(False)


def test_a_lone_estop_button_is_one_size_for_both_faces(qtbot):
    button = EStopButton()
    qtbot.addWidget(button)
    button.show()
    armed = button.size()
    button.show_latched(True)
    QApplication.processEvents()
    assert button.size() == armed and button.minimumSize() == button.maximumSize()


@pytest.mark.parametrize("remembered", [QRect(40, 30, 1880, 1040), QRect(1500, 900, 1280, 800)])
def test_a_remembered_geometry_is_pulled_inside_the_screen(qtbot, monkeypatch, remembered):
    """Saved on a 1920×1080 monitor (or placed off this screen), opened on the laptop."""
    big = MainWindow(robot="nosuchrobot", remember=False)  # no pipeline: only its geometry is wanted
    qtbot.addWidget(big)
    big.setGeometry(remembered)
    saved = base64.b64encode(bytes(big.saveGeometry())).decode()
    big.close()
    AppSettings(last_profile="nosuchrobot", window_geometry=saved).save()
    monkeypatch.setattr(window_geometry, "available_geometry", lambda _window: QRect(LAPTOP))
    win = MainWindow(remember=True, offer_recovery=False)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitUntil(lambda: LAPTOP.contains(win.frameGeometry()), timeout=5_000)
    win.close()


def test_clamped_keeps_a_fitting_window_where_it_is():
    inside = QRect(100, 50, 900, 600)
    assert window_geometry.clamped(inside, LAPTOP) == inside
    assert window_geometry.clamped(QRect(-50, -20, 2000, 1200), LAPTOP) == LAPTOP
    assert window_geometry.clamped(QRect(900, 500, 800, 400), LAPTOP) == QRect(566, 368, 800, 400)


def test_render_sizes_keep_the_pixel_budget_at_the_widgets_aspect():
    from telesim_gui.ui.twin_view import render_size

    for width, height in ((604, 510), (1100, 560), (500, 700), (320, 240)):
        w, h = render_size(width, height, 640 * 480)
        assert w % 8 == 0 and w <= max(width, 8)
        assert w * h <= 640 * 480 * 1.03
        assert w / h == pytest.approx(width / height, rel=0.02)


def test_the_twin_view_is_drawn_at_its_own_aspect_and_filled(laptop, qtbot):
    view = laptop.twin_view
    qtbot.waitUntil(lambda: laptop.renderer is not None and laptop.renderer.wait_ready(0), timeout=90_000)
    wanted = view.wanted_render_size()
    qtbot.waitUntil(lambda: laptop.renderer.size == wanted and view.has_frame
                    and (view._image.width(), view._image.height()) == wanted, timeout=30_000)
    assert wanted[0] / wanted[1] == pytest.approx(view.width() / view.height(), rel=0.02)
    image = view.grab().toImage()
    for y in (1, image.height() - 2):  # no letterbox bar above or below the picture
        row = [image.pixelColor(x, y) for x in range(0, image.width(), 16)]
        empty = sum(1 for c in row if (c.red(), c.green(), c.blue()) == (32, 34, 38))
        assert empty < len(row) / 2, f"row {y} is the empty background"


def test_a_preset_is_framed_again_for_a_new_aspect_and_a_moved_view_is_kept(laptop, qtbot):
    from telesim_gui.render import camera

    qtbot.waitUntil(lambda: laptop.renderer is not None and laptop.renderer.wait_ready(0), timeout=90_000)
    renderer, profile = laptop.renderer, laptop.session.profile
    name = laptop.view_box.currentText()
    w, h = renderer.size
    render_fit.fit_main(laptop, w - 96, h)  # narrower: the preset moves back to keep the task in the picture
    assert renderer.camera() == camera.preset(profile, name, (w - 96) / h)
    moved = camera.orbit(renderer.camera(), 20.0, 0.0)
    renderer.set_camera(moved)
    render_fit.fit_main(laptop, w, h)
    assert renderer.camera() == moved
    laptop.set_view(name)


def test_a_screen_smaller_than_any_lab_screen_keeps_a_usable_window():
    tiny = QRect(0, 0, 800, 600)
    area = window_geometry.usable(tiny)
    assert area.size() == window_geometry.SMALLEST
    assert window_geometry.usable(LAPTOP) == LAPTOP  # a laptop's screen is used as it is


def test_the_second_view_is_drawn_at_its_docks_aspect(laptop, qtbot):
    qtbot.waitUntil(lambda: laptop.renderer is not None and laptop.renderer.wait_ready(0), timeout=90_000)
    laptop.second_view_action.trigger()  # as the toolbar button does
    try:
        view = laptop.second_view
        qtbot.waitUntil(lambda: view.isVisible() and view.has_frame, timeout=30_000)

        def drawn_at_its_aspect() -> bool:
            stats = laptop.renderer.stats("second")
            return (stats["width"], stats["height"]) == view.wanted_render_size()

        qtbot.waitUntil(drawn_at_its_aspect, timeout=30_000)
        w, h = view.wanted_render_size()
        assert w / h == pytest.approx(view.width() / view.height(), rel=0.03)
    finally:
        laptop.second_view_action.trigger()


def test_the_assistance_box_shows_without_scrolling(laptop, qapp):
    dock = _raised(qapp, laptop, "connection")
    box = dock.findChild(QWidget, "assist-box")
    assert box is not None and box.isVisible()
    top_left = box.mapTo(dock, QPoint(0, 0))
    assert dock.rect().contains(QRect(top_left, box.size())), \
        f"the Assistance box {QRect(top_left, box.size())} is outside its dock {dock.rect()}: scrolled away"
