"""A condition drives the window: when a session reaches it, its robot profile is opened (if
another one is open) and its pose source switched on (if it is not the keyboard and mouse), so
the participant meets the setup the protocol names and the journal's robot column is true.

What cannot be set up is said in words and left to the experimenter; the study goes on (the
virtual controller drives meanwhile), because stopping a participant's visit helps nobody.
"""

from __future__ import annotations

from pathlib import Path

from telesim_gui.core.config.registry import LoadedProfile, looks_like_path
from telesim_gui.core.study.protocol import Condition


def robot_matches(loaded: LoadedProfile | None, robot: str) -> bool:
    """Is `robot` (a name, name:variant or a profile file) the profile already open?"""
    if loaded is None:
        return False
    if looks_like_path(robot):
        return Path(robot).expanduser().resolve() == Path(loaded.path).resolve()
    return robot == loaded.label


def set_up_condition(window, condition: Condition) -> list[str]:
    """Open the condition's robot and source in `window` (a MainWindow); the problems, if any."""
    where = f"Condition {condition.name}"
    loaded = window.session.loaded if window.session is not None else None
    if not robot_matches(loaded, condition.robot) and not window.open_profile(condition.robot):
        return [f"{where}: the robot profile '{condition.robot}' cannot be opened (its problems are shown "
                "in the window); choose a working profile before starting the phase"]
    problems = []
    if condition.source != "virtual" and window.controller is not None:
        try:
            window.controller.use_source(condition.source)
        except ValueError as exc:
            problems.append(f"{where}: the source '{condition.source}' cannot be opened ({exc}); "
                            "the virtual controller drives meanwhile — connect it in the Connection panel")
    if condition.gripper != "sim":
        problems.append(f"{where}: connect the gripper '{condition.gripper}' yourself (the window keeps the "
                        "simulated one), or start the app with --gripper")
    return problems
