"""The docks around the twin view: one panel each, re-attached when the profile changes.

Panels observe the controller's models; they are rebuilt for each profile (joints, planes and
fingers differ between robots), the docks themselves stay so the layout is remembered.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDockWidget, QLabel, QScrollArea


class Docks:
    def __init__(self, window):
        self.window = window
        self.docks: dict[str, QDockWidget] = {}
        for key, title, area in (("connection", "Connection", Qt.DockWidgetArea.LeftDockWidgetArea),
                                 ("safety", "Safety", Qt.DockWidgetArea.RightDockWidgetArea),
                                 ("gripper", "Gripper", Qt.DockWidgetArea.RightDockWidgetArea),
                                 ("pipeline", "Pipeline", Qt.DockWidgetArea.LeftDockWidgetArea),
                                 ("plots", "Live plots", Qt.DockWidgetArea.BottomDockWidgetArea)):
            dock = QDockWidget(title, window)
            dock.setObjectName(f"dock-{key}")  # saveState() finds docks by name
            dock.setWidget(QLabel("—"))
            window.addDockWidget(area, dock)
            self.docks[key] = dock
        # The twin view stays the largest thing in the window: two columns of tabbed panels and
        # a short strip of plots (an experimenter rearranges; the layout is remembered).
        window.tabifyDockWidget(self.docks["safety"], self.docks["gripper"])
        window.tabifyDockWidget(self.docks["connection"], self.docks["pipeline"])
        self.docks["safety"].raise_()
        self.docks["connection"].raise_()
        self.panels: dict[str, object] = {}

    def apply_default_sizes(self) -> None:
        """Side columns and the plot strip sized so the twin view stays the largest part (once the
        window is shown: Qt ignores dock sizes before that)."""
        w = self.window
        # On a large screen the side columns take a share of the width, so the plane table
        # shows more of its columns; on a laptop they stay at what their panels need.
        side = max(300, round(w.width() * 0.2))
        w.resizeDocks([self.docks["connection"], self.docks["safety"]], [side, max(330, side + 60)],
                      Qt.Orientation.Horizontal)
        w.resizeDocks([self.docks["plots"]], [170], Qt.Orientation.Vertical)

    def add_second_view(self, view) -> None:
        dock = QDockWidget("Second view", self.window)
        dock.setObjectName("dock-second")
        dock.setWidget(view)
        self.window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, dock)
        dock.setVisible(False)
        self.docks["second"] = dock

    def add_study(self, panel) -> None:
        """The Study dock stays for the window's life: a study outlives profile switches (its
        conditions open other robots), so its panel is not rebuilt with the others."""
        dock = QDockWidget("Study", self.window)
        dock.setObjectName("dock-study")
        dock.setWidget(vertical_scroll(panel))  # the panel is taller than a laptop's dock column
        self.window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, dock)
        self.window.tabifyDockWidget(self.docks["gripper"], dock)
        self.docks["safety"].raise_()
        self.docks["study"] = dock

    def attach(self, controller) -> None:
        self.detach()
        for key, panel in build_panels(controller).items():
            if key != "plots":
                # A source and two outputs with their drivers' forms, the safety limits: taller
                # than a laptop's column, and they must not push the twin view smaller.
                self.docks[key].setWidget(vertical_scroll(panel))
            else:
                self.docks[key].setWidget(panel)
            self.panels[key] = panel

    def detach(self) -> None:
        for key, panel in self.panels.items():
            stop = getattr(panel, "stop", None)
            if stop is not None:
                stop()
            holder = self.docks[key].widget()
            self.docks[key].setWidget(QLabel("—"))
            panel.deleteLater()
            if holder is not panel:  # the scroll area around it
                holder.deleteLater()
        self.panels = {}


def vertical_scroll(panel) -> QScrollArea:
    """`panel` in a scroll area that scrolls up and down only, and is never narrower than the
    panel: scrolled sideways, a dock hid its list boxes' arrows and the ends of its lines."""
    scroll = QScrollArea()
    scroll.setWidgetResizable(True)
    scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
    scroll.setWidget(panel)
    bar = scroll.verticalScrollBar().sizeHint().width()
    scroll.setMinimumWidth(panel.minimumSizeHint().width() + bar + 2 * scroll.frameWidth())
    return scroll


def build_panels(controller) -> dict:
    from telesim_gui.ui.panels import build_all

    return build_all(controller)
