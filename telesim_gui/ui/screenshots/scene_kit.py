"""What every screenshot scene shares: waiting on a condition with Qt's loop running, giving a
window its size, knowing its twin picture is the one it shows now, and grabbing it to a PNG.

A scene never sleeps a fixed time to "let it load": on a loaded 2-core PC that is a picture of
a half-started window. It waits for what it means (a running pipeline, a frame drawn after the
last command the renderer was sent), with a generous timeout that ends in one line saying what
never came.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QEventLoop, QSize, Qt, QTimer
from PySide6.QtWidgets import QApplication, QWidget

READY_TIMEOUT_S = 120.0  # a cold start on a busy 2-core PC (meshes, caches) takes tens of seconds
PANELS_POLL_S = 1.2  # the docks poll what they show at 2–4 Hz: a little more than their slowest poll


class SceneFailed(RuntimeError):
    """A scene could not be shown as it should; the message is one line for people."""


def wait_until(ready: Callable[[], bool], what: str, timeout_s: float = READY_TIMEOUT_S,
               poll_ms: int = 100) -> None:
    """Run Qt's event loop until ready() is true; SceneFailed naming `what` if it never is."""
    if ready():
        return
    loop = QEventLoop()
    deadline = time.monotonic() + timeout_s
    outcome: dict[str, object] = {}

    def check() -> None:
        try:
            done = ready()
        except Exception as exc:  # noqa: BLE001 — said as the scene's failure, not lost in Qt's loop
            outcome["error"] = exc
            done = True
        if done or time.monotonic() > deadline:
            outcome["done"] = done
            loop.quit()

    timer = QTimer()
    timer.setInterval(poll_ms)
    timer.timeout.connect(check)
    timer.start()
    loop.exec()
    timer.stop()
    error = outcome.get("error")
    if isinstance(error, SceneFailed):
        raise error
    if isinstance(error, Exception):
        raise SceneFailed(f"{what}: {type(error).__name__}: {error}") from error
    if not outcome.get("done"):
        raise SceneFailed(f"{what}: not within {timeout_s:g} s")


def let_run(seconds: float) -> None:
    """Qt's loop runs for `seconds` (timers fire, panels poll): for what has no condition to wait on."""
    loop = QEventLoop()
    QTimer.singleShot(max(0, round(seconds * 1000)), loop.quit)
    loop.exec()


def give_size(window: QWidget, size: tuple[int, int]) -> None:
    """The window at exactly `size`, at the top left of its screen's free area: as a maximized
    window on a screen that size is (the README's pictures are named by it)."""
    wanted = QSize(*size)
    screen = window.screen()
    if screen is not None:
        window.move(screen.availableGeometry().topLeft())
    window.resize(wanted)
    smallest = window.minimumSizeHint()
    if smallest.width() > wanted.width() or smallest.height() > wanted.height():
        raise SceneFailed(f"the window cannot be {size[0]}x{size[1]}: it needs at least "
                          f"{smallest.width()}x{smallest.height()}")
    wait_until(lambda: window.size() == wanted, f"the window taking the size {size[0]}x{size[1]}", timeout_s=20)


def twin_caught_up(window, fitted: bool = True) -> Callable[[], bool]:
    """A check: the window's twin view shows a frame drawn after every command its renderer had
    been sent when the check first found the picture in order (its renderer up, a frame in the
    view and, if `fitted`, the picture at the view's own aspect). The renderer draws after each
    command it applies, so the frame catches up even when nothing moves."""
    mark: dict[str, int] = {}

    def ready() -> bool:
        r, view = window.renderer, window.twin_view
        if r is not None and r.error is not None:
            raise SceneFailed(f"the twin's renderer failed: {r.error}")
        if r is None or r.renderer is None or not view.has_frame:
            return False
        if fitted and tuple(r.size) != view.wanted_render_size():
            mark.clear()  # a resize is on its way: wait for its frame
            return False
        sent, drawn, _frame = r.drawn()
        mark.setdefault("sent", sent)
        return drawn >= mark["sent"]

    return ready


def grab(window: QWidget, path: Path, size: tuple[int, int]) -> Path:
    """The window as Qt draws it, to a PNG of exactly `size` (a widget grab: the same picture
    under an X server and under the offscreen platform)."""
    QApplication.processEvents()
    if (window.width(), window.height()) != size:
        raise SceneFailed(f"the window is {window.width()}x{window.height()}, not the {size[0]}x{size[1]} asked for")
    picture = window.grab()
    if (picture.width(), picture.height()) != size:
        # A high-DPI screen doubles the pixels; the README's pictures are the window's own size.
        picture = picture.scaled(QSize(*size), Qt.AspectRatioMode.IgnoreAspectRatio,
                                 Qt.TransformationMode.SmoothTransformation)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not picture.save(str(path), "PNG"):
        raise SceneFailed(f"{path}: the screenshot could not be written")
    return path
