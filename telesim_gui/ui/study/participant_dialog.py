"""Who takes part next: a pseudonymous ID, the participant number that sets their condition order
(shown as it changes), the consent tick and the protocol's pre-questionnaire.

Names must never reach the journal, so an ID is refused unless it looks like a code (P07, S-012):
the journal accepts any short token, the window is where a person would type a name.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from PySide6.QtWidgets import (
    QCheckBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QLabel,
    QLineEdit,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.protocol import Protocol
from telesim_gui.core.study.questionnaires import parse_answers
from telesim_gui.core.study.records import Participant
from telesim_gui.ui.study.labels import problem_label
from telesim_gui.ui.study.questionnaire_dialog import required_message
from telesim_gui.ui.study.questionnaire_form import QuestionnaireForm, scrolled

PSEUDONYM = re.compile(r"^[A-Za-z]{0,4}[-_.]?\d{1,6}$")  # up to 4 letters, then digits
Begin = Callable[[Participant], "str | None"]  # a problem to show, or None when the session started
CONSENT_PROBLEM = "Tick the consent box: no session starts without the participant's informed consent."


def pseudonym_problem(participant_id: str) -> str | None:
    if not participant_id:
        return "Enter a participant ID such as P07."
    if not PSEUDONYM.match(participant_id):
        return (f"“{participant_id}” looks like a name, not a code: use a pseudonymous ID such as P07 "
                "(up to 4 letters, then digits). Names are never stored.")
    return None


def order_text(protocol: Protocol, number: int) -> str:
    return " → ".join(c.name for c in protocol.order_for(number))


class ParticipantDialog(QDialog):
    def __init__(self, protocol: Protocol, on_begin: Begin, next_number: int = 1, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("participant-dialog")
        self.setWindowTitle(f"New participant — {protocol.name}")
        self.setModal(False)  # the main window (and its E-stop) stays usable
        self.protocol, self.on_begin = protocol, on_begin
        self.id_edit = QLineEdit()
        self.id_edit.setPlaceholderText("P07")
        self.number_box = QSpinBox()
        self.number_box.setRange(1, 99_999)
        self.number_box.setValue(next_number)
        self.order_label = QLabel()
        self.order_label.setObjectName("condition-order")
        self.number_box.valueChanged.connect(self._show_order)
        self.consent_box = QCheckBox("The participant has read the information sheet and given informed consent")
        self.form = QuestionnaireForm([protocol.questionnaires.pre])
        scroll = scrolled(self.form)
        self.error = problem_label("participant-error")
        buttons = QDialogButtonBox()
        self.begin_button = buttons.addButton("Start session", QDialogButtonBox.ButtonRole.AcceptRole)
        buttons.addButton(QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.submit)
        buttons.rejected.connect(self.reject)
        who = QFormLayout()
        who.addRow("Participant ID", self.id_edit)
        who.addRow("Participant number", self.number_box)
        who.addRow("Condition order", self.order_label)
        column = QVBoxLayout(self)
        column.addLayout(who)
        column.addWidget(self.consent_box)
        column.addWidget(scroll, 1)
        column.addWidget(self.error)
        column.addWidget(buttons)
        self._shown: tuple[str, str] | None = None  # (what the error is about, its text)
        self.id_edit.textChanged.connect(lambda _t: self._recheck("id"))
        self.number_box.valueChanged.connect(lambda _n: self._recheck("number"))
        self.consent_box.toggled.connect(lambda _on: self._recheck("consent"))
        self.form.changed.connect(lambda: self._recheck("form"))
        self._show_order(next_number)
        self.resize(640, 560)
        self.id_edit.setFocus()  # the first thing to fill in

    def _show_order(self, number: int) -> None:
        cycle = self.protocol.cycle
        self.order_label.setText(f"{order_text(self.protocol, number)}   "
                                 f"({self.protocol.order}; recruit in multiples of {cycle})")

    def _problem(self, about: str) -> str | None:
        """What is wrong with one part of the dialog now ("id", "consent" or "form"), if anything."""
        if about == "id":
            return pseudonym_problem(self.id_edit.text().strip())
        if about == "consent":
            return None if self.consent_box.isChecked() else CONSENT_PROBLEM
        missing = self.form.missing()
        if missing:
            return required_message(missing)
        try:
            parse_answers([self.protocol.questionnaires.pre], self.form.values())
        except ValueError as exc:
            return str(exc)
        return None

    def first_problem(self) -> tuple[str, str] | None:
        """(what it is about, the message) of the first thing to fix, top of the dialog first."""
        for about in ("id", "consent", "form"):
            problem = self._problem(about)
            if problem:
                return about, problem
        return None

    def participant(self) -> Participant | str:
        """The participant as entered, or the one message saying what is missing."""
        problem = self.first_problem()
        if problem:
            return problem[1]
        answers = parse_answers([self.protocol.questionnaires.pre], self.form.values())
        return Participant(self.id_edit.text().strip(), self.number_box.value(), consent=True, answers=answers)

    def submit(self) -> None:
        problem = self.first_problem()
        if problem is None:
            found = self.participant()
            refused = found if isinstance(found, str) else self.on_begin(found)
            problem = ("begin", refused) if refused else None  # the ID or number refused by the journal
        if problem:
            self._say(problem)
            return
        self.accept()

    def _say(self, problem: tuple[str, str] | None) -> None:
        self._shown = problem
        self.error.setText(problem[1] if problem else "")
        self.error.setVisible(problem is not None)

    def _recheck(self, changed: str) -> None:
        """An edit to what the error is about: the error goes once that is fixed (no stale
        "Enter a participant ID" beside a filled-in ID). A count of unanswered questions follows
        the answers; any other new problem waits for the next Start session."""
        if self._shown is None:
            return
        about, text = self._shown
        if about == "begin":  # the journal refused this ID or number: either edit may fix it
            if changed in ("id", "number"):
                self._say(None)
            return
        if about != changed:
            return
        now = self._problem(about)
        if now is None or (now != text and about != "form"):
            self._say(None)
        elif now != text:
            self._say((about, now))
