"""Opening recordings from the main window: the file is read on a worker thread (a recording
with its replay index opens in a fraction of a second, but an older one is read message by
message, ~2 s per minute of a 500 Hz session and more with cameras), the replay window is built
on the window's thread once it is, and each window is kept until it closes."""

from __future__ import annotations

import threading

from PySide6.QtCore import QObject, Qt, QTimer, Signal

from telesim_gui.ui.replay.app import ReplayUnavailable, load_replay
from telesim_gui.ui.replay.elided_label import elided
from telesim_gui.ui.replay.window import ReplayWindow

POLL_MS = 100


class ReplayOpener(QObject):
    opened = Signal(object)  # the ReplayWindow, shown
    failed = Signal(str)  # one line for people

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.windows: list[ReplayWindow] = []
        self.loading: list[str] = []

    def open(self, path: str, renderer: str | None = "auto") -> None:
        result: dict = {}

        def load():
            try:
                result["value"] = load_replay(path)
            except ReplayUnavailable as exc:
                result["error"] = str(exc)
            except Exception as exc:  # noqa: BLE001 - a reader bug is a message, not a dead thread
                result["error"] = f"{path}: cannot be replayed ({type(exc).__name__}: {exc})"

        self.loading.append(path)
        self.window.statusBar().showMessage(f"Loading {self._short(path)}…")
        worker = threading.Thread(target=load, name="load-recording", daemon=True)
        worker.start()

        def check():
            if worker.is_alive():
                QTimer.singleShot(POLL_MS, check)
                return
            self.loading.remove(path)
            if "error" in result:
                self.window.statusBar().showMessage(result["error"], 15_000)
                self.failed.emit(result["error"])
                return
            timeline, loaded = result["value"]
            replay = ReplayWindow(timeline, loaded, renderer=renderer)
            replay.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)  # forgotten once closed
            replay.destroyed.connect(lambda *_: self._forget(replay))
            self.windows.append(replay)
            replay.show()
            self.window.statusBar().showMessage(timeline.warning or f"Replaying {self._short(path)}", 8000)
            self.opened.emit(replay)

        QTimer.singleShot(POLL_MS, check)

    def _short(self, path: str) -> str:
        """A long path cut in the middle (its file name kept) to half the status bar."""
        bar = self.window.statusBar()
        return elided(str(path), bar, max(bar.width() // 2, 200))

    def _forget(self, replay) -> None:
        if replay in self.windows:
            self.windows.remove(replay)

    def close_all(self) -> None:
        for replay in list(self.windows):
            replay.close()
        self.windows.clear()
