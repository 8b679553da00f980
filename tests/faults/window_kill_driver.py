"""Run by tests/faults/test_window_kills.py on a real X server: the app's window, then its
pipeline's process and its renderer's process killed with SIGKILL, one after the other, as a
crash of either would end them. Prints one JSON line of what the window showed at each step."""

from __future__ import annotations

import json
import os
import signal
import sys
import time


def wait(app, condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        app.processEvents()
        if condition():
            return True
        time.sleep(0.02)
    return False


def main() -> int:
    from PySide6.QtWidgets import QApplication

    from telesim_gui.ui.main_window import MainWindow

    app = QApplication(sys.argv)
    win = MainWindow(robot="ur3_t42", remember=False)
    win.show()
    seen: dict = {"platform": app.platformName()}
    c = win.controller
    seen["ready"] = wait(app, lambda: c.health == "running" and win.renderer.wait_ready(0)
                         and win.twin_view.painted_frames > 0, 180)
    # The pipeline's process dies: the window latches the E-stop, says so, and offers a restart.
    pipeline_pid = c.pid
    os.kill(pipeline_pid, signal.SIGKILL)
    seen["pipeline_dead_said"] = wait(app, lambda: win.banner.isVisible() and c.health == "dead", 20)
    seen["banner"] = win.banner.text.text()
    seen["latched_after_kill"] = c.estop_latched
    seen["estop_button"] = win.estop_button.text()
    win.banner.restart_button.click()
    seen["pipeline_restarted"] = wait(app, lambda: c.health == "running" and c.pid != pipeline_pid, 180)
    seen["latched_after_restart"] = c.estop_latched
    # The renderer's process dies: the last picture greys out, and a new renderer draws again.
    renderer_pid = win.renderer.pid
    painted = win.twin_view.painted_frames
    os.kill(renderer_pid, signal.SIGKILL)
    seen["renderer_dead_greyed"] = wait(app, lambda: win.twin_view.greyed, 20)
    seen["renderer_restarted"] = wait(app, lambda: win.renderer.pid != renderer_pid and win.renderer.wait_ready(0)
                                      and not win.twin_view.greyed and win.twin_view.painted_frames > painted, 180)
    seen["window_visible"] = win.isVisible()
    win.close()
    app.processEvents()
    print(json.dumps(seen))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
