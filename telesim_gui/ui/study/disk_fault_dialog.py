"""The study folder's disk failed mid-study (full, read-only, removed): say so at once, in a
dialog the experimenter cannot miss, with what was not logged and what to do.

Not modal and never exec()'d: the session's clock and the twin go on while it shows, and the
experimenter may fix the disk and carry on with it open. A fault that goes on (a full disk
refusing every checkpoint) updates the dialog's text instead of stacking new ones.
"""

from __future__ import annotations

from PySide6.QtWidgets import QMessageBox, QWidget

TITLE = "The study folder failed"
AFTER = ("Everything logged before this is in the journal. The session stays where it was: once the "
         "disk is back (space freed, the folder writable or back in place), carry on — repeat what "
         "was not logged.")


class DiskFaultDialog(QMessageBox):
    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("disk-fault")
        self.setIcon(QMessageBox.Icon.Critical)
        self.setWindowTitle(TITLE)
        self.setStandardButtons(QMessageBox.StandardButton.Ok)
        self.setModal(False)

    def say(self, fault: str, not_done: str = "") -> None:
        """Show `fault` (its one line) and what it stopped; raise the dialog if it is already up."""
        self.setText(fault)
        self.setInformativeText(f"{not_done[:1].upper()}{not_done[1:]}. {AFTER}" if not_done else AFTER)
        self.show()
        self.raise_()
