"""The questionnaires after a condition (SEQ, and SUS / NASA-TLX when the protocol has them), as
one dialog generated from their data.

Not modal: the main window, and its E-stop, stay usable while the participant answers. Closing
it without submitting leaves the questionnaire due; the panel's Next button brings it back.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.questionnaires import Item, Questionnaire
from telesim_gui.ui.study.labels import problem_label
from telesim_gui.ui.study.questionnaire_form import QuestionnaireForm, scrolled

Submit = Callable[[Mapping[str, object]], "str | None"]  # a problem to show, or None when recorded


def required_message(missing: list[Item]) -> str:
    """One line for every unanswered required item, however many: the first few by name."""
    names = ", ".join(f"“{_short(item.prompt)}”" for item in missing[:3])
    more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
    left = "1 is left" if len(missing) == 1 else f"{len(missing)} are left"
    return f"Please answer every question marked * ({left}: {names}{more})."


def _short(prompt: str, limit: int = 40) -> str:
    return prompt if len(prompt) <= limit else prompt[: limit - 1].rstrip() + "…"


class QuestionnaireDialog(QDialog):
    def __init__(self, questionnaires: list[Questionnaire], title: str, on_submit: Submit,
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("questionnaire-dialog")
        self.setWindowTitle(title)
        self.setModal(False)
        self.on_submit = on_submit
        self.form = QuestionnaireForm(questionnaires)
        scroll = scrolled(self.form)
        self.error = problem_label("questionnaire-error")
        buttons = QDialogButtonBox()
        self.submit_button = buttons.addButton("Submit", QDialogButtonBox.ButtonRole.AcceptRole)
        buttons.addButton("Later", QDialogButtonBox.ButtonRole.RejectRole)
        buttons.accepted.connect(self.submit)
        buttons.rejected.connect(self.reject)
        column = QVBoxLayout(self)
        column.addWidget(scroll, 1)
        column.addWidget(self.error)
        column.addWidget(buttons)
        self.resize(900, 640)

    def submit(self) -> None:
        missing = self.form.missing()
        if missing:
            self.show_error(required_message(missing))
            return
        problem = self.on_submit(self.form.values())
        if problem:
            self.show_error(problem)
            return
        self.accept()

    def show_error(self, text: str) -> None:
        self.error.setText(text)
        self.error.show()
