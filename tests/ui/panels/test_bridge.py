"""Model events reach panels on the GUI thread, later, and never after the panel is gone."""

from __future__ import annotations

import threading

from PySide6.QtWidgets import QWidget

from telesim_gui.core.events import Emitter
from telesim_gui.ui.panels.bridge import GuiBridge


def test_an_event_from_another_thread_is_delivered_on_the_gui_thread(qtbot):
    emitter, seen = Emitter(), []
    owner = QWidget()
    qtbot.addWidget(owner)
    GuiBridge(emitter, lambda v: seen.append((v, threading.current_thread() is threading.main_thread())), owner)
    worker = threading.Thread(target=emitter.emit, args=("limits applied",))
    worker.start()
    worker.join()
    qtbot.waitUntil(lambda: seen == [("limits applied", True)])


def test_an_event_from_the_gui_thread_is_delivered_after_the_edit_returns(qtbot):
    emitter, seen = Emitter(), []
    owner = QWidget()
    qtbot.addWidget(owner)
    GuiBridge(emitter, seen.append, owner)
    emitter.emit(1)
    assert seen == []  # not inside the emit: a widget's own signal may be what caused it
    qtbot.waitUntil(lambda: seen == [1])
