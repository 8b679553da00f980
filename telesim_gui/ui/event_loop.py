"""The Qt application and its event loop, for the commands that open one window and run until
it closes (`telesim-gui` and `telesim-gui replay`)."""

from __future__ import annotations

import signal
import sys

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QWidget

from telesim_gui import __version__


def application() -> QApplication:
    """The process's QApplication (made once), named for the desktop and the settings."""
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("telesim-gui")
    app.setApplicationVersion(__version__)
    return app


def run_until_closed(app: QApplication, window: QWidget, quit_after: float | None = None) -> None:
    """Run the event loop until the last window closes, or `quit_after` seconds have passed."""
    # Ctrl+C in the terminal closes the window properly (its renderer process goes with it).
    signal.signal(signal.SIGINT, lambda *_: window.close())
    keepalive = QTimer()
    keepalive.start(250)  # lets Python see the signal while Qt's loop runs
    keepalive.timeout.connect(lambda: None)
    if quit_after is not None:
        QTimer.singleShot(int(quit_after * 1000), window.close)
    app.lastWindowClosed.connect(app.quit)
    app.exec()
    window.close()
