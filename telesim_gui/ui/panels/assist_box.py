"""The Assistance box of the Connection panel: how the twin helps outside a study (direct,
assisted grasp while A is held, blend), with the protocol's default parameters. During a study
phase the protocol decides and the box is disabled (`locked` says why). The mode changes only
while the arm is disengaged: the pipeline's refusal is shown here, and the box goes back to the
mode the pipeline runs. It shows the pipeline's published mode, never the window's guess."""

from __future__ import annotations

from PySide6.QtWidgets import QComboBox, QGroupBox, QLabel, QVBoxLayout
from shiboken6 import isValid

from telesim_gui.core.study.protocol import Assistance
from telesim_gui.core.teleop.commands import SetAssistance
from telesim_gui.core.teleop.requests import Post
from telesim_gui.ui.pipeline_calls import gone, submit

MODES = (("direct", "Direct: no help"), ("assisted_grasp", "Assisted grasp: hold A near a cube"),
         ("blend", "Blend: leans towards the predicted cube"))


class AssistBox(QGroupBox):
    def __init__(self, controller, parent=None):
        super().__init__("Assistance", parent)
        self.setObjectName("assist-box")
        self.controller = controller
        self.locked = ""  # why the box may not change the mode now ("": it may)
        self.waiting = False
        self.refused = False  # the message is the pipeline's refusal of the last choice
        self.combo = QComboBox()
        self.combo.setObjectName("assist-mode")
        for mode, text in MODES:
            self.combo.addItem(text, mode)
        self.combo.activated.connect(self._chosen)  # the experimenter's choice, not ours below
        self.message = QLabel()
        self.message.setObjectName("assist-message")
        self.message.setWordWrap(True)
        box = QVBoxLayout(self)
        box.addWidget(self.combo)
        box.addWidget(self.message)

    def choose(self, mode: str) -> None:
        """As the experimenter picks a mode in the box (tests do the same)."""
        index = self.combo.findData(mode)
        self.combo.setCurrentIndex(index)
        self._chosen(index)

    def _chosen(self, index: int) -> None:
        mode = self.combo.itemData(index)
        if self.locked or mode is None:
            return
        self.waiting = True
        self.message.setText("setting…")
        self.poll()

        def answered(problem: str | None) -> None:
            if not isValid(self):
                return
            self.waiting = False
            self.message.setText(problem or "")
            self.refused = bool(problem)
            self.poll()

        submit(self.controller, Post(SetAssistance(Assistance(mode=mode))), lambda _v: answered(None), answered)

    def poll(self) -> None:
        c = self.controller
        if self.refused and not gone(c) and not c.status().engaged:
            # A mode is refused while engaged; disengaged, the refusal is old news and would
            # read as if the box still could not change the mode.
            self.refused = False
            self.message.setText("")
        if not self.waiting:
            index = self.combo.findData(c.assist_state.mode)
            if index >= 0 and index != self.combo.currentIndex():
                self.combo.setCurrentIndex(index)  # setCurrentIndex does not fire `activated`
        self.combo.setEnabled(not self.locked and not self.waiting and not gone(c))
        self.combo.setToolTip(self.locked or "How the twin helps the operator; changed only while disengaged")
