"""Core Emitters fire on whatever thread changed the model (the pipeline's, a device's, the GUI's);
widgets may only be touched on the GUI thread. A GuiBridge re-emits each value through a queued
Qt signal, so the panel's slot always runs later, on the GUI thread, outside the edit that caused it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

from PySide6.QtCore import QObject, Qt, Signal

from telesim_gui.core.events import Emitter


class GuiBridge(QObject):
    arrived = Signal(object)

    def __init__(self, emitter: Emitter, slot: Callable[[object], None], owner: QObject):
        """Deliver `emitter`'s values to `slot` on the GUI thread for as long as `owner` lives."""
        super().__init__(owner)
        # Queued even when emitted on the GUI thread: a model edit made from inside a widget's
        # signal (a Remove button's click) must not rebuild that widget under its own feet.
        self.arrived.connect(slot, Qt.ConnectionType.QueuedConnection)
        forward = self._forward

        def detach(*_):
            # The model outlives its panels: a closed panel must not stay subscribed.
            with contextlib.suppress(ValueError):
                emitter.disconnect(forward)

        self._detach = detach
        emitter.connect(forward)
        self.destroyed.connect(detach)

    def _forward(self, value) -> None:
        try:
            self.arrived.emit(value)
        except RuntimeError:  # deleted on the GUI thread while another thread was emitting
            self._detach()
