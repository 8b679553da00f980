"""Dialogs opened from the main window; each edits a Qt-free draft from the core."""
