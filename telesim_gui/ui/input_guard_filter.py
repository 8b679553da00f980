"""Keys and the mouse wheel in the main window go where the operator means them, whatever has
the keyboard focus.

A lab found a chosen profile's combo box keeping the focus, so the virtual controller's arrows
and Page Up switched the robot (restarting both processes) instead of moving the hand; the wheel
over the plane table tilted a live plane instead of scrolling; Space did nothing while a number
field had the focus. One application-wide event filter settles it for every widget of the
window, its floating docks included (its dialogs keep their own keys, but for Esc):

- Esc trips the E-stop everywhere, a text field included (an open list closes as well). In the
  window's own dialogs (a question, the limits editor) Esc trips it too, and the dialog then
  takes it as usual (No, Cancel): in a hurry, Esc must work whatever has just popped up.
- Space trips the E-stop everywhere except where a person types text (a line edit that is not
  a number box's, a plain- or rich-text editor): there it types a space, so a participant's
  ID or a note can hold one. Esc is the key that works in every field.
- The virtual controller's keys (arrows, Page Up/Down, [ ] ; ' G) move the virtual controller
  whatever has the focus (a number box, a table, a button, a list), except in a text field,
  where they edit the text.
- The assist key (A) is held, not pressed: its press and its release go to `assist_key(held)`
  (the OS's auto-repeat of a held key is no new press), wherever the focus is but a text field;
  when the window loses the keyboard (another window, another application) it is let go, since
  its release would go elsewhere and the twin would go on helping. On X11 a held key repeats as
  release-press pairs, and Qt marks a pair as auto-repeat only when the press has already
  arrived as it reads the release: under Xvfb on a busy machine most pairs came unmarked, and
  a held A let go 25 times a second, each time ending the twin's approach (and arming a new
  one). So a release is taken RELEASE_SETTLE_MS later, unless A is pressed again meanwhile; a
  person cannot let go and press again that fast.
- In a number box, the window's letter keys (E engage, H home, the study's P L D X T …) work
  as everywhere else: no number has letters, so the box has no use for them.
- A combo box that is not open takes no key (its arrows and letters would choose an item, and
  the Robot box's item is a new profile); opened with the mouse, its list takes keys as usual.
- The wheel never changes a number box, a combo box or a slider: the event goes on to what is
  around it (the plane table scrolls; scroll bars still scroll). The twin view's wheel still zooms.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import (
    QAbstractSpinBox,
    QApplication,
    QComboBox,
    QDialog,
    QLineEdit,
    QPlainTextEdit,
    QSlider,
    QTextEdit,
    QWidget,
)

from telesim_gui.ui.virtual_keys import ASSIST_KEY, MOVES

VIRTUAL_KEYS = frozenset({*MOVES, Qt.Key.Key_G})
COMMAND_MODIFIERS = (Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.AltModifier
                     | Qt.KeyboardModifier.MetaModifier)
# The window no longer gets the keyboard: a held assist key's release would go elsewhere.
LOSING_KEYS = (QEvent.Type.WindowDeactivate, QEvent.Type.ApplicationDeactivate, QEvent.Type.Hide)
FOCUS_KEYS = (Qt.Key.Key_Tab, Qt.Key.Key_Backtab)  # moving the focus on is not choosing anything
# How long a release of A waits for the press of an auto-repeat pair Qt did not recognise: X11
# repeats at 25-30 Hz by default and sends the pair at once; 80 ms of help more after a real
# release is nothing the gates, the disengage or the E-stop wait for.
RELEASE_SETTLE_MS = 80
KEY_HELP = ("E-stop: Esc anywhere; Space anywhere except while typing in a text field (it types a "
            "space there). The virtual controller's keys work whatever has the focus, except in a text field.")


def number_field(widget: QWidget | None) -> bool:
    return isinstance(widget, QAbstractSpinBox) or (
        isinstance(widget, QLineEdit) and isinstance(widget.parentWidget(), QAbstractSpinBox))


def text_field(widget: QWidget | None) -> bool:
    """A field where a person types text (a space, arrows to move the cursor)."""
    if isinstance(widget, QLineEdit):
        return not number_field(widget) and not widget.isReadOnly()
    return isinstance(widget, QPlainTextEdit | QTextEdit) and not widget.isReadOnly()


def _letter(event) -> bool:
    return Qt.Key.Key_A <= event.key() <= Qt.Key.Key_Z and not event.modifiers() & COMMAND_MODIFIERS


class InputGuard(QObject):
    def __init__(self, window: QWidget, trip_estop: Callable[[], None], virtual_key: Callable[[int], None],
                 assist_key: Callable[[bool], None] | None = None):
        """`trip_estop()`: the window's E-stop; `virtual_key(key)`: one of VIRTUAL_KEYS pressed;
        `assist_key(held)`: the assist key went down (True) or up, or was let go for it (False)."""
        super().__init__(window)
        self.window = window
        self.trip_estop = trip_estop
        self.virtual_key = virtual_key
        self.assist_key = assist_key
        self.assist_held = False
        self._release = QTimer(self)  # a release of A waiting to be sure it is not auto-repeat
        self._release.setSingleShot(True)
        self._release.setInterval(RELEASE_SETTLE_MS)
        self._release.timeout.connect(lambda: self._assist(False))
        QApplication.instance().installEventFilter(self)
        window.destroyed.connect(self.remove)

    def remove(self, *_args) -> None:
        app = QApplication.instance()
        if app is not None:
            app.removeEventFilter(self)

    def owns(self, widget) -> bool:
        """Is `widget` part of the window (a floating dock or an open list included, a dialog not)?"""
        return self._where(widget) == "window"

    def _where(self, widget) -> str | None:
        """"window", "dialog" (one of the window's dialogs) or None (another window's)."""
        dialog = False
        while isinstance(widget, QWidget):
            if widget is self.window:
                return "dialog" if dialog else "window"
            dialog = dialog or isinstance(widget, QDialog)
            widget = widget.parentWidget()
        return None

    def eventFilter(self, obj, event) -> bool:
        kind = event.type()
        if kind in LOSING_KEYS:
            if obj is self.window or kind == QEvent.Type.ApplicationDeactivate:
                self._assist(False)
            return False
        if kind == QEvent.Type.KeyRelease:
            return self._assist_release(obj, event)
        if kind not in (QEvent.Type.KeyPress, QEvent.Type.ShortcutOverride, QEvent.Type.Wheel):
            return False
        where = self._where(obj)
        if where == "dialog" and kind == QEvent.Type.KeyPress and event.key() == Qt.Key.Key_Escape:
            self._dialog_escape(obj)
            return False  # the dialog closes (No, Cancel) as it would without us
        if where != "window":
            return False
        if kind == QEvent.Type.Wheel:
            return self._wheel(obj, event)
        if kind == QEvent.Type.ShortcutOverride:
            if number_field(obj) and _letter(event):
                event.ignore()  # not the box's: the window's shortcut takes the key
                return True
            return False
        return self._key(obj, event)

    def _dialog_escape(self, obj) -> None:
        # One press reaches the dialog's focused widget first, then each parent that passes it
        # on: it trips once, on the first.
        if obj is (QApplication.focusWidget() or obj.window()):
            self.trip_estop()

    @staticmethod
    def _wheel(obj, event) -> bool:
        if isinstance(obj, QAbstractSpinBox | QComboBox | QSlider):  # not a scroll bar: it scrolls
            event.ignore()  # handed on to the parent: a table or a scroll area scrolls
            return True
        return False

    def _key(self, obj, event) -> bool:
        focus = QApplication.focusWidget()
        target = focus if self.owns(focus) else obj
        key = event.key()
        if key == Qt.Key.Key_Escape:
            self.trip_estop()
            popup = QApplication.activePopupWidget()
            if popup is not None:
                popup.close()
            event.accept()
            return True
        if text_field(target):
            return False  # typing: every other key is the field's
        if key == Qt.Key.Key_Space:
            self.trip_estop()
            event.accept()
            return True
        if _inside_popup(obj) or _inside_popup(target):
            return False  # an open list: its arrows choose in it, as the operator opened it to
        if key in VIRTUAL_KEYS and not event.modifiers() & COMMAND_MODIFIERS:
            self.virtual_key(key)
            event.accept()
            return True
        if key == ASSIST_KEY and self.assist_key is not None and not event.modifiers() & COMMAND_MODIFIERS:
            if self._release.isActive():
                self._release.stop()  # the press of an auto-repeat pair: the key is still down
            elif not event.isAutoRepeat():
                self._assist(True)
            event.accept()
            return True
        if isinstance(target, QComboBox) and not target.isEditable() and key not in FOCUS_KEYS:
            event.accept()  # a closed combo box chooses nothing from the keyboard
            return True
        return False

    def _assist_release(self, obj, event) -> bool:
        if event.key() != ASSIST_KEY or event.isAutoRepeat() or not self.assist_held or self._where(obj) != "window":
            return False
        self._release.start()  # let go in RELEASE_SETTLE_MS, unless A is pressed again
        event.accept()
        return True

    def _assist(self, held: bool) -> None:
        self._release.stop()  # a focus loss lets go at once; a press keeps the key held
        if self.assist_key is None or held == self.assist_held:
            return
        self.assist_held = held
        self.assist_key(held)


def _inside_popup(widget) -> bool:
    popup = QApplication.activePopupWidget()
    return popup is not None and (widget is popup or popup.isAncestorOf(widget))
