"""A driver's declared parameters as a form: the panel owns no knowledge of any one device.

Choices become a list, booleans a check box, the rest a line edit showing the default. spec()
turns what was typed into the driver's spec string, or a ValueError saying which field is wrong;
a driver that is unavailable here shows why instead of a form.
"""

from __future__ import annotations

from PySide6.QtWidgets import QCheckBox, QComboBox, QFormLayout, QLabel, QLineEdit, QWidget

from telesim_gui.core.devices.registry import DriverEntry
from telesim_gui.ui.panels.widgets import shrinkable


def _label(name: str) -> str:
    return name.replace("_", " ").capitalize()


class ParamForm(QWidget):
    def __init__(self, entry: DriverEntry, prefix: str, parent: QWidget | None = None):
        super().__init__(parent)
        self.entry = entry
        self.fields: dict[str, QWidget] = {}
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        if entry.unavailable or entry.cls is None:
            note = QLabel(f"Unavailable: {entry.unavailable}")
            note.setObjectName(f"{prefix}-{entry.scheme}-unavailable")
            note.setWordWrap(True)
            form.addRow(note)
            return
        if not entry.cls.PARAMS:
            form.addRow(QLabel("No settings."))
        for param in entry.cls.PARAMS:
            if param.choices:
                widget = QComboBox()
                if param.default is None:  # the profile decides unless one is chosen here
                    widget.addItem("")
                widget.addItems(list(param.choices))
                if param.default in param.choices:
                    widget.setCurrentText(str(param.default))
            elif param.kind is bool:
                widget = QCheckBox()
                widget.setChecked(bool(param.default))
            else:
                widget = QLineEdit("" if param.default is None else str(param.default))
                widget.setPlaceholderText("default" if param.default is None else str(param.default))
            widget.setObjectName(f"{prefix}-{entry.scheme}-{param.name}")
            widget.setToolTip(param.help)
            if isinstance(widget, QComboBox):
                shrinkable(widget)
            form.addRow(_label(param.name), widget)
            self.fields[param.name] = widget

    @property
    def available(self) -> bool:
        return self.entry.cls is not None and not self.entry.unavailable

    def values(self) -> dict:
        out = {}
        for name, widget in self.fields.items():
            if isinstance(widget, QComboBox):
                out[name] = widget.currentText()
            elif isinstance(widget, QCheckBox):
                out[name] = widget.isChecked()
            else:
                out[name] = widget.text().strip()
        return out

    def spec(self) -> str:
        if not self.available:
            raise ValueError(f"{self.entry.title} is unavailable: {self.entry.unavailable}")
        try:
            return self.entry.cls.format_spec(self.values())
        except ValueError as exc:
            raise ValueError(f"{self.entry.title}: {exc}") from None
