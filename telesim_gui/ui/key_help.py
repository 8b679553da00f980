"""The keyboard help (F1 or ?): every key the main window answers, read from the window itself.

The list is built each time it is shown from the window's QActions and QShortcuts (the toolbar,
the recording, the study's event keys, whatever a panel added), so a new shortcut is listed
without anyone editing a help text. The keys that are not shortcuts (the virtual controller's,
taken by the input guard, and the mouse in the view) come from the tables that drive them.

It is a tool window that never takes the keyboard: while it is open, Space and Esc still trip
the E-stop and the virtual controller's keys still move the hand.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence, QShortcut
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from telesim_gui.ui.virtual_keys import ROLES

NAME = "key-help"
MOUSE = (("Drag", "turn the camera around the arm"), ("Right- or middle-drag", "pan the camera"),
         ("Wheel", "zoom"), ("Ctrl+drag", "move the virtual controller's hand on the table's plane"))
E_STOP_NOTE = ("Esc trips the E-stop everywhere, in a text field too; Space everywhere except while typing "
               "in a text field (it types a space there). The virtual controller's keys work whatever has "
               "the focus, except in a text field.")


def key_text(sequence: QKeySequence) -> str:
    return sequence.toString(QKeySequence.SequenceFormat.NativeText)


def _owned_by(obj, window) -> bool:
    """Is `obj` (an action or a shortcut) one of this window's, not a replay window's or a dialog's?"""
    parent = obj.parent()
    while parent is not None and not isinstance(parent, QWidget):
        parent = parent.parent()
    return parent is not None and parent.window() is window


def _name(obj) -> str:
    text = (obj.text() or obj.toolTip()) if isinstance(obj, QAction) else (obj.whatsThis() or obj.objectName())
    # A mnemonic's & is not shown in a menu, so not here either ("&&" is a shown "&").
    return (text or "(no name)").replace("&&", "\0").replace("&", "").replace("\0", "&")


def window_shortcuts(window) -> list[tuple[str, str]]:
    """(keys, what) for every QAction and QShortcut of `window` that has a key, E-stop first."""
    rows: list[tuple[str, str]] = []
    for action in window.findChildren(QAction):
        keys = [key_text(k) for k in action.shortcuts() if not k.isEmpty()]
        if keys and _owned_by(action, window):
            rows.append((", ".join(keys), _name(action)))
    for shortcut in window.findChildren(QShortcut):
        keys = [key_text(k) for k in shortcut.keys() if not k.isEmpty()]  # noqa: SIM118 (a QShortcut, not a dict)
        if keys and _owned_by(shortcut, window):
            rows.append((", ".join(keys), _name(shortcut)))
    rows = sorted(set(rows), key=lambda row: (not row[1].lower().startswith("e-stop"), row[1].lower()))
    return rows


def virtual_controller_keys() -> list[tuple[str, str]]:
    return [(key_text(QKeySequence(key)), what) for key, what in ROLES.items()]


class KeyHelp(QWidget):
    def __init__(self, window):
        # A tool window of the main window: its keys stay the main window's (Qt counts a
        # non-modal tool window as part of its parent for shortcuts), and it takes no focus.
        super().__init__(window, Qt.WindowType.Tool | Qt.WindowType.WindowDoesNotAcceptFocus)
        self.setObjectName(NAME)
        self.setAttribute(Qt.WidgetAttribute.WA_ShowWithoutActivating)
        self.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.setWindowTitle("Keyboard help — TELESIM-GUI")
        self.window_ = window
        box = QVBoxLayout(self)
        self.table = QTableWidget(0, 2)
        self.table.setObjectName("key-help-table")
        self.table.setHorizontalHeaderLabels(["Keys", "What it does"])
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        note = QLabel(E_STOP_NOTE)
        note.setWordWrap(True)
        close = QPushButton("Close (F1)")
        close.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        close.clicked.connect(self.hide)
        box.addWidget(note)
        box.addWidget(self.table, 1)
        box.addWidget(close)
        self.resize(560, 620)

    def sections(self) -> list[tuple[str, list[tuple[str, str]]]]:
        return [("The window's keys", window_shortcuts(self.window_)),
                ("The virtual controller (Engage first)", virtual_controller_keys()),
                ("The mouse in the twin view", list(MOUSE))]

    def rows(self) -> list[tuple[str, str]]:
        """What the table lists (section titles left out)."""
        return [row for _title, rows in self.sections() for row in rows]

    def refresh(self) -> None:
        self.table.setRowCount(0)
        for title, rows in self.sections():
            self._add(title, "", heading=True)
            for keys, what in rows:
                self._add(keys, what)
        self.table.resizeRowsToContents()

    def _add(self, keys: str, what: str, heading: bool = False) -> None:
        row = self.table.rowCount()
        self.table.insertRow(row)
        first = QTableWidgetItem(keys)
        if heading:
            font = first.font()
            font.setBold(True)
            first.setFont(font)
            self.table.setSpan(row, 0, 1, 2)
        self.table.setItem(row, 0, first)
        self.table.setItem(row, 1, QTableWidgetItem(what))

    def toggle(self) -> None:
        """F1 / ?: shown (listing the keys as they are now), or hidden again."""
        if self.isVisible():
            self.hide()
            return
        self.refresh()
        if not self.isVisible():  # beside the window's right edge, over its docks, not the twin
            frame = self.window_.frameGeometry()
            self.move(max(frame.left(), frame.right() - self.width() - 24), frame.top() + 80)
        self.show()
        self.raise_()
