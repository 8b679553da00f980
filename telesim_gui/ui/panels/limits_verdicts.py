"""The pipeline's word on each live limits edit, carried back to LimitsModel.

LimitsModel accepts any edit the schema accepts; the running pipeline can still refuse one (a
joint would be outside its new range). Then the model must show what actually runs again, or
every panel would display limits that are not in force.
"""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import QObject

from telesim_gui.core.teleop.protocol import Teleop
from telesim_gui.core.teleop.status import LimitsResult
from telesim_gui.ui.panels.bridge import GuiBridge

REFUSAL_PREFIX = "not applied: "  # the pipeline's wording; the safety panel adds its own


def follow_pipeline_verdicts(controller: Teleop, owner: QObject) -> GuiBridge:
    """Revert `controller.limits` to the profile in force whenever the pipeline refuses one,
    for as long as `owner` lives. Call once per controller (the main window does)."""

    def judge(result: LimitsResult) -> None:
        if not result.applied:
            # The profile the pipeline runs, as it judged: later edits may already be queued.
            why = result.message.removeprefix(REFUSAL_PREFIX)
            controller.limits.revert_to(replace(result, message=why, running=result.running or controller.loaded.profile))

    return GuiBridge(controller.limits_applied, judge, owner)
