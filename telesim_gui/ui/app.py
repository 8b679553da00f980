"""Start the GUI: the QApplication, the main window, and the screenshot mode used for the docs."""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication

from telesim_gui.ui.event_loop import application, run_until_closed
from telesim_gui.ui.main_window import MainWindow

SCREENSHOT_TIMEOUT_S = 90


def _screenshot_when_drawn(app: QApplication, window: MainWindow, path: Path, result: dict) -> None:
    waited = {"ms": 0}

    def attempt():
        waited["ms"] += 200
        # The picture, the renderer's name and a running pipeline, then a second more so every
        # panel has polled what it shows (they poll at 2–4 Hz).
        ready = (window.twin_view.has_frame and window.renderer is not None and window.renderer.wait_ready(0)
                 and window.controller is not None and window.controller.status().rate_hz > 100)
        if ready and "since" not in waited:
            waited["since"] = waited["ms"]
        drawn = ("since" in waited and waited["ms"] - waited["since"] >= 1200) or bool(window.problems)
        if not drawn and waited["ms"] < SCREENSHOT_TIMEOUT_S * 1000:
            QTimer.singleShot(200, attempt)
            return
        if not drawn:
            print(f"{path}: no twin frame was drawn within {SCREENSHOT_TIMEOUT_S} s", file=sys.stderr)
            result["code"] = 1
        else:
            # Grab from the screen, not by rendering the widget: this is what the X server shows.
            geometry = window.frameGeometry()
            shot = window.screen().grabWindow(0, geometry.x(), geometry.y(), geometry.width(), geometry.height())
            path.parent.mkdir(parents=True, exist_ok=True)
            if not shot.save(str(path)):
                print(f"{path}: the screenshot could not be written", file=sys.stderr)
                result["code"] = 1
            else:
                print(f"wrote {path} (renderer: {window.renderer.renderer_detail if window.renderer else 'none'})")
        window.close()
        app.quit()

    QTimer.singleShot(500, attempt)


def run_gui(robot: str | None = None, renderer: str = "auto", screenshot: Path | None = None,
            quit_after: float | None = None, devices: dict[str, str] | None = None) -> int:
    app = application()
    app.setDesktopFileName("telesim-gui")  # Wayland matches the window to the menu entry's icon
    # Screenshots for the docs must not depend on (or change) the user's remembered settings.
    window = MainWindow(robot=robot, renderer=renderer, remember=screenshot is None, devices=devices)
    window.show()
    result = {"code": 0}
    if screenshot is not None:
        _screenshot_when_drawn(app, window, screenshot, result)
    run_until_closed(app, window, quit_after)
    return result["code"]
