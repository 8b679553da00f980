"""A condition drives the window: when a session reaches it, its robot profile is opened (if
another one is open) and its pose source switched on (if it is not the keyboard and mouse), so
the participant meets the setup the protocol names and the journal's robot column is true.

What cannot be set up is said in words and left to the experimenter; the study goes on (the
virtual controller drives meanwhile), because stopping a participant's visit helps nobody.
While a device is live (a pose source other than the virtual controller, a real robot), the
window asks before switching away from it; the source is asked for without waiting, and its
answer is reported when it comes.

The robot switches as the Robot box switches it (ui/robot_switch.py): the loading state shows,
and edits made in the docks and not saved are offered for saving first.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from telesim_gui.core.config.registry import LoadedProfile, looks_like_path
from telesim_gui.core.study.protocol import Condition
from telesim_gui.core.teleop.requests import UseSource
from telesim_gui.ui.confirm import confirm_if_live
from telesim_gui.ui.pipeline_calls import submit
from telesim_gui.ui.robot_switch import KEPT_DEVICES

Report = Callable[[list[str]], None]


def robot_matches(loaded: LoadedProfile | None, robot: str) -> bool:
    """Is `robot` (a name, name:variant or a profile file) the profile already open?"""
    if loaded is None:
        return False
    if looks_like_path(robot):
        return Path(robot).expanduser().resolve() == Path(loaded.path).resolve()
    return robot == loaded.label


def set_up_condition(window, condition: Condition, report: Report) -> None:
    """Open the condition's robot and source in `window` (a MainWindow); report(problems) once
    it is done or cannot be (an empty list: all set up)."""
    where = f"Condition {condition.name}"
    loaded = window.session.loaded if window.session is not None else None
    switches = [what for what, needed in (("robot", not robot_matches(loaded, condition.robot)),
                                          ("pose source", condition.source != "virtual")) if needed]
    if not switches:
        report(_gripper_problems(condition))
        return

    def kept(why: str = KEPT_DEVICES) -> None:
        report([f"{where}: not set up — {why}; switch the "
                f"{' and '.join(switches)} yourself before starting the phase"])

    action = f"{where} needs its {' and '.join(switches)}: switch now"
    if "robot" not in switches:
        confirm_if_live(window, window.controller, action, lambda: _set_up_source(window, condition, report), kept)
        return

    def switched(opened: bool) -> None:
        if not opened:
            report([f"{where}: the robot profile '{condition.robot}' cannot be opened (its problems are shown "
                    "in the window); choose a working profile before starting the phase"])
            return
        _set_up_source(window, condition, report)  # the one question above covered the source too

    # The window's own switch: it asks about a live device, offers unsaved edits, shows loading.
    window.controls.robot_switch.request(condition.robot, action, then=switched, kept=kept)


def _set_up_source(window, condition: Condition, report: Report) -> None:
    where = f"Condition {condition.name}"
    problems = _gripper_problems(condition)
    if condition.source == "virtual" or window.controller is None:
        report(problems)
        return

    def refused(message: str) -> None:
        report([f"{where}: the source '{condition.source}' cannot be opened ({message}); "
                "the virtual controller drives meanwhile — connect it in the Connection panel", *problems])

    window.statusBar().showMessage(f"{where}: connecting the source '{condition.source}'…", 10_000)
    submit(window.controller, UseSource(condition.source), lambda _v: report(problems), refused)


def _gripper_problems(condition: Condition) -> list[str]:
    if condition.gripper == "sim":
        return []
    return [f"Condition {condition.name}: connect the gripper '{condition.gripper}' yourself (the window "
            "keeps the simulated one), or start the app with --gripper"]
