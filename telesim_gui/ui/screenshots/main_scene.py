"""The main window at work on a laptop's screen or a desktop's: the default profile as a first
start opens it (no device connected, nothing remembered), engaged with the virtual controller
and its hand moved a little with the keys, so the arm has left home, the target and the tool
point are drawn and the live plots have something to show. Engaging hides the getting-started
card, as it does for anyone who has read it."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication

from telesim_gui.ui.main_window import MainWindow
from telesim_gui.ui.screenshots.scene_kit import (
    PANELS_POLL_S,
    SceneFailed,
    give_size,
    grab,
    let_run,
    twin_caught_up,
    wait_until,
)

PIPELINE_RUNNING_HZ = 100  # what the window's own screenshot mode calls a running 500 Hz pipeline
# The hand's way from its start: the virtual controller's keys, pressed this many times each.
HAND_MOVES = ((Qt.Key.Key_Left, 24), (Qt.Key.Key_PageDown, 14), (Qt.Key.Key_Up, 8))
KEY_GAP_S = 0.03  # as a held key repeats: the hand glides, the pipeline follows at its caps
TRACKED_S = 1.5  # the arm reaching the hand at the speed caps, and a plot's worth of it
MAX_ENGAGES = 20  # past this many holds the PC is too busy for the scene: said, not retried for ever


def window_ready(window: MainWindow):
    """A check: the pipeline process runs its loop and the twin view shows the newest picture."""
    twin = twin_caught_up(window)

    def ready() -> bool:
        if window.problems:
            raise SceneFailed(f"the profile cannot be opened: {window.problems[0]}")
        c = window.controller
        return c is not None and c.status().rate_hz > PIPELINE_RUNNING_HZ and twin()

    return ready


def open_main_window(size: tuple[int, int], renderer: str = "auto", robot: str | None = None) -> MainWindow:
    """A shown main window at `size` on `robot` (default: the default profile), its pipeline
    running and its twin drawn, its panels polled. It reads and writes no settings
    (remember=False) and offers no interrupted study."""
    window = MainWindow(robot=robot, renderer=renderer, remember=False, offer_recovery=False)
    try:
        window.show()
        QApplication.processEvents()  # the window's own first placing (on show) comes before ours
        give_size(window, size)
        window.docks.apply_default_sizes()  # the docks' shares of the width the window has now
        settle_on(window)
    except BaseException:
        window.close()  # its pipeline and renderer processes go with it
        raise
    return window


def settle_on(window: MainWindow) -> None:
    """Wait until the window is ready, let its panels poll, and wait for the newest picture again."""
    wait_until(window_ready(window), "the main window's pipeline running and its twin drawn")
    let_run(PANELS_POLL_S)
    wait_until(window_ready(window), "the main window's twin drawn after its panels updated")


def keep_engaged(window: MainWindow):
    """A check that engages again (E, as the experimenter would) when a hold closed the window's
    gate — on a busy PC a stalled pipeline process trips its watchdog, or the autopilot's hand
    outruns it and trips the jump guard, and the pipeline lets go, as it must — and is True
    while the arm tracks, engaged, as the status bar says."""
    engages = [0]

    def engaged() -> bool:
        status = window.controller.status()
        if status.estopped:
            raise SceneFailed(f"the E-stop tripped ({status.hold_reason})")
        # Pressed only once the Engage action shows the closed gate: pressed while it still shows
        # it open, the toggle would be a release.
        if not status.operator_enabled and not window.engage_action.isChecked():
            if engages[0] >= MAX_ENGAGES:
                raise SceneFailed(f"the pipeline let go {MAX_ENGAGES} times ({status.hold_reason})")
            engages[0] += 1
            window.engage_action.trigger()
            return False
        return status.engaged and window.state_label.text() == "ENGAGED"

    return engaged


def engage_and_move(window: MainWindow) -> None:
    """Engage (the toolbar's Engage, E) and move the hand with the virtual controller's keys."""
    if not window.engage_action.isChecked():  # checked, a press would be a release
        window.engage_action.trigger()
    wait_until(lambda: window.controller.status().engaged, "the virtual controller engaged", timeout_s=30)
    for key, times in HAND_MOVES:
        for _ in range(times):
            window.virtual_key(key)
            let_run(KEY_GAP_S)
    let_run(TRACKED_S)


def shoot_on(robot: str | None, path: Path, size: tuple[int, int], renderer: str) -> list[Path]:
    window = open_main_window(size, renderer, robot)
    try:
        engage_and_move(window)
        settle_on(window)
        # The picture is taken while the arm tracks, its newest frame drawn.
        engaged, drawn = keep_engaged(window), window_ready(window)
        wait_until(lambda: engaged() and drawn(), "the arm engaged and the twin drawn")
        return [grab(window, path, size)]
    finally:
        window.close()


def shoot(out_dir: Path, size: tuple[int, int], work: Path, renderer: str = "auto") -> list[Path]:
    return shoot_on(None, out_dir / f"main-window-{size[0]}x{size[1]}.png", size, renderer)


def shoot_baxter(out_dir: Path, size: tuple[int, int], work: Path, renderer: str = "auto") -> list[Path]:
    """The same on the two-armed Baxter (the virtual controller's hand drives its default arm)."""
    return shoot_on("baxter", out_dir / "main-window-baxter.png", size, renderer)
