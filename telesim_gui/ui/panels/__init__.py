"""Dockable panels that observe the teleoperation core: each shows only what a model holds and
edits only through the model's methods."""

from telesim_gui.ui.panels.build import build_all
from telesim_gui.ui.panels.connection_panel import ConnectionPanel
from telesim_gui.ui.panels.gripper_panel import GripperPanel
from telesim_gui.ui.panels.limits_verdicts import follow_pipeline_verdicts
from telesim_gui.ui.panels.pipeline_panel import PipelinePanel
from telesim_gui.ui.panels.plots_panel import PlotsPanel
from telesim_gui.ui.panels.safety_panel import SafetyPanel

__all__ = ["ConnectionPanel", "GripperPanel", "PipelinePanel", "PlotsPanel", "SafetyPanel", "build_all",
           "follow_pipeline_verdicts"]
