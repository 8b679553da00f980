"""Where the main window opens and how big: on the screen it is on, never past its edges.

A lab laptop at 1366×768 lost the status bar below the screen to a fixed 1280×800 window. So the
first start fills most of the screen's available area (the part panels and docks of the desktop
leave free), and a remembered geometry — saved on another, larger monitor, say — is pulled back
inside the screen it opens on. Qt only knows the window manager's frame once the window is shown,
so `fit_inside` runs again then, with the real frame.
"""

from __future__ import annotations

from PySide6.QtCore import QMargins, QRect, QSize
from PySide6.QtWidgets import QWidget

# A small screen is used whole; on a large one a little desktop stays visible around the window.
SMALL_SCREEN = QSize(1500, 950)
# Narrower or lower than this, the docks leave the twin view a strip: on a screen that small
# (none a lab runs a study on) the window keeps this size and runs past the screen's edge.
SMALLEST = QSize(1280, 720)
LARGE_FRACTION = 0.9
# Before the window is shown the frame is unknown: room for a typical title bar and borders.
GUESSED_FRAME = QMargins(4, 32, 4, 4)


def frame_margins(window: QWidget) -> QMargins:
    """The window manager's frame around the window's client area (a guess before it is shown)."""
    handle = window.windowHandle()
    if handle is None or not window.isVisible():
        return GUESSED_FRAME
    m = handle.frameMargins()
    return QMargins(m.left(), m.top(), m.right(), m.bottom())


def default_rect(available: QRect, frame: QMargins = GUESSED_FRAME) -> QRect:
    """The frame rectangle a first start opens in: all of a small screen, 90 % of a large one."""
    small = available.width() <= SMALL_SCREEN.width() or available.height() <= SMALL_SCREEN.height()
    fraction = 1.0 if small else LARGE_FRACTION
    size = QSize(round(available.width() * fraction), round(available.height() * fraction))
    rect = QRect(available.topLeft(), size)
    rect.moveCenter(available.center())
    return rect


def clamped(frame_rect: QRect, available: QRect) -> QRect:
    """`frame_rect` no larger than `available` and moved inside it (as little as possible)."""
    rect = QRect(frame_rect.topLeft(), frame_rect.size().boundedTo(available.size()))
    if rect.right() > available.right():
        rect.moveRight(available.right())
    if rect.bottom() > available.bottom():
        rect.moveBottom(available.bottom())
    if rect.left() < available.left():
        rect.moveLeft(available.left())
    if rect.top() < available.top():
        rect.moveTop(available.top())
    return rect


def place(window: QWidget, frame_rect: QRect) -> None:
    """Give the window this frame rectangle (its client area is the frame less the margins)."""
    inner = frame_rect.marginsRemoved(frame_margins(window))
    # Never below what the docks need: Qt would refuse the size and leave the window as it was.
    window.resize(inner.size().expandedTo(window.minimumSizeHint()))
    window.move(frame_rect.topLeft())  # move() places the frame, not the client area


def available_geometry(window: QWidget) -> QRect:
    screen = window.screen()
    return screen.availableGeometry() if screen is not None else QRect(0, 0, 1366, 768)


def usable(available: QRect) -> QRect:
    """The area the window is fitted into: the screen's available area, at least SMALLEST."""
    return QRect(available.topLeft(), available.size().expandedTo(SMALLEST))


def open_default(window: QWidget, available: QRect | None = None) -> None:
    """The first start's geometry on the screen the window is on (or `available`)."""
    area = usable(available if available is not None else available_geometry(window))
    place(window, default_rect(area, frame_margins(window)))


def fit_inside(window: QWidget, available: QRect | None = None) -> bool:
    """Shrink and move the window so its frame lies inside the screen's available area;
    True if it had to change."""
    if window.isMaximized() or window.isFullScreen():
        return False  # the window manager keeps those inside the screen
    area = usable(available if available is not None else available_geometry(window))
    inner = window.geometry()
    frame = inner.marginsAdded(frame_margins(window))
    fitted = clamped(frame, area)
    if fitted == frame:
        return False
    place(window, fitted)
    return True
