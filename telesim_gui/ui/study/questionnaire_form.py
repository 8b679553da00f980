"""A form built from questionnaire data (core/study/questionnaires.py), one row per item: a scale
as a row of radio buttons between its anchors, a number as a spin box, a choice as a list, free
text as a line. Nothing is pre-selected: an answer the participant did not give must not be
recorded as the scale's first value."""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QFormLayout,
    QGridLayout,
    QLabel,
    QLineEdit,
    QRadioButton,
    QScrollArea,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.core.study.questionnaires import Item, Questionnaire

UNANSWERED = "—"


class ScaleRow(QWidget):
    """min … max as radio buttons with their values beneath (inner anchors too), the end anchors
    at either side: compact enough for the NASA-TLX's 21 points in one row."""

    def __init__(self, item: Item, parent: QWidget | None = None):
        super().__init__(parent)
        assert item.min is not None and item.max is not None
        grid = QGridLayout(self)
        grid.setContentsMargins(0, 0, 0, 0)
        grid.setHorizontalSpacing(6)
        grid.setVerticalSpacing(0)
        self.group = QButtonGroup(self)
        self.buttons: dict[int, QRadioButton] = {}
        self.labels: dict[int, QLabel] = {}
        self.low, self.high = QLabel(item.anchors.get(item.min, "")), QLabel(item.anchors.get(item.max, ""))
        grid.addWidget(self.low, 0, 0, 2, 1)
        values = range(item.min, item.max + 1, item.step)
        for column, value in enumerate(values, start=1):
            button = QRadioButton()
            button.setObjectName(f"{item.id}-{value}")
            button.setToolTip(str(value))
            self.group.addButton(button)  # no ids: Qt reads id -1 as "assign one", and -1 may be a value
            self.buttons[value] = button
            inner = item.anchors.get(value) if value not in (item.min, item.max) else None
            self.labels[value] = label = QLabel(f"{value}\n{inner}" if inner else str(value))
            label.setAlignment(Qt.AlignmentFlag.AlignHCenter | Qt.AlignmentFlag.AlignTop)
            grid.addWidget(button, 0, column, Qt.AlignmentFlag.AlignHCenter)
            grid.addWidget(label, 1, column)
        grid.addWidget(self.high, 0, len(values) + 1, 2, 1)
        grid.setColumnStretch(len(values) + 2, 1)

    def value(self) -> int | None:
        return next((value for value, button in self.buttons.items() if button.isChecked()), None)


class NumberBox(QSpinBox):
    """min … max, with one step below min meaning 'not answered' (shown as a dash)."""

    def __init__(self, item: Item, parent: QWidget | None = None):
        super().__init__(parent)
        assert item.min is not None and item.max is not None
        self.item = item
        self.setRange(item.min - 1, item.max)
        self.setSpecialValueText(UNANSWERED)
        self.setValue(item.min - 1)

    def answer(self) -> int | None:
        return None if self.value() < self.item.min else self.value()  # type: ignore[operator]


class QuestionnaireForm(QWidget):
    changed = Signal()  # an answer was given or changed (a dialog rechecks what it said is missing)

    def __init__(self, questionnaires: list[Questionnaire], parent: QWidget | None = None):
        super().__init__(parent)
        self.questionnaires = questionnaires
        self.items: dict[str, Item] = {}
        self.fields: dict[str, QWidget] = {}
        column = QVBoxLayout(self)
        for questionnaire in questionnaires:
            title = QLabel(f"<b>{questionnaire.title}</b>")
            column.addWidget(title)
            if questionnaire.instructions:
                note = QLabel(questionnaire.instructions)
                note.setWordWrap(True)
                column.addWidget(note)
            form = QFormLayout()
            form.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapAllRows)  # the prompt above its answer
            form.setVerticalSpacing(10)
            column.addLayout(form)
            for item in questionnaire.items:
                self.items[item.id] = item
                self.fields[item.id] = field = _field(item)
                field.setObjectName(f"item-{item.id}")
                _on_change(field, self.changed.emit)
                prompt = QLabel(item.prompt + (" *" if item.required else ""))
                prompt.setWordWrap(True)
                prompt.setMinimumWidth(520)  # a wrapped label would otherwise squeeze to a narrow column
                form.addRow(prompt, field)
        column.addStretch(1)

    def values(self) -> dict[str, object]:
        """Every item's answer as given, unanswered ones left out (so parse_answers names them)."""
        found: dict[str, object] = {}
        for item_id, field in self.fields.items():
            value = _value(field)
            if value is not None and value != "":
                found[item_id] = value
        return found

    def missing(self) -> list[Item]:
        given = self.values()
        return [item for item_id, item in self.items.items() if item.required and item_id not in given]


def scrolled(form: QWidget) -> QScrollArea:
    """A questionnaire is longer than a laptop's screen: the form scrolls, its dialog's buttons stay."""
    scroll = QScrollArea()
    scroll.setWidgetResizable(True)
    scroll.setWidget(form)
    return scroll


def _field(item: Item) -> QWidget:
    if item.kind == "scale":
        return ScaleRow(item)
    if item.kind == "number":
        return NumberBox(item)
    if item.kind == "choice":
        box = QComboBox()
        box.addItem(UNANSWERED, None)
        for option in item.options:
            box.addItem(option, option)
        return box
    return QLineEdit()


def _on_change(field: QWidget, slot) -> None:
    if isinstance(field, ScaleRow):
        field.group.buttonToggled.connect(lambda *_: slot())
    elif isinstance(field, QSpinBox):
        field.valueChanged.connect(lambda *_: slot())
    elif isinstance(field, QComboBox):
        field.currentIndexChanged.connect(lambda *_: slot())
    elif isinstance(field, QLineEdit):
        field.textChanged.connect(lambda *_: slot())


def _value(field: QWidget) -> object:
    if isinstance(field, ScaleRow):
        return field.value()
    if isinstance(field, NumberBox):
        return field.answer()
    if isinstance(field, QComboBox):
        return field.currentData()
    assert isinstance(field, QLineEdit)
    return field.text().strip()
