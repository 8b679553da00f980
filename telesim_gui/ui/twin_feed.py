"""The twin follows the pipeline: every window tick takes in what the process published and, when
the arm, the gripper, the target or a cube moved, shows it in the twin and the renderer's markers.

Ctrl+drag in the view grabs the virtual controller's hand: it then moves by as much as the
pointer does, on the plane at the target's height (relative, so grabbing never makes the hand
jump). Nothing here raises when the pipeline's process is gone: the twin just stops following.
"""

from __future__ import annotations

import numpy as np

from telesim_gui.ui.pipeline_calls import fire


def cubes_moved(a: dict, b: dict, tol: float = 1e-4) -> bool:
    """Did any cube move by more than `tol` (m, or quaternion component)? A resting cube in the
    physics drifts by nanometres; that must not keep the renderer drawing."""
    if a.keys() != b.keys():
        return True
    return any(max(abs(x - y) for x, y in zip((*pa, *qa), (*pb, *qb), strict=True)) > tol
               for (pa, qa), (pb, qb) in ((a[k], b[k]) for k in a))


class TwinFeed:
    def __init__(self, window):
        self.window = window
        self.reset()
        self._drag_from = None

    def reset(self) -> None:
        self._last_fed = None
        self._last_target = None
        self._last_cubes: dict = {}

    def tick(self) -> None:
        w = self.window
        c = w.controller
        if c is None or w.session is None:
            return
        c.poll()
        w.study_link.mode.take_auto_events(c)  # every poll, so none is kept for a later phase
        cmd = c.latest.get()
        if cmd is None or cmd is self._last_fed:
            return
        last, self._last_fed = self._last_fed, cmd
        target = c.target
        cubes = c.cube_poses()
        if (last is not None and np.array_equal(cmd.q, last.q) and cmd.gripper.position == last.gripper.position
                and target is None and self._last_target is None and not cubes_moved(cubes, self._last_cubes)):
            return  # a new command, the same arm: a still scene must not keep the renderer busy
        self._last_target, self._last_cubes = target, cubes
        self._show(cmd, cubes)

    def resend(self) -> None:
        """A new renderer: show it the twin as it is now, even if no new command comes (the
        pipeline may be gone too)."""
        c = self.window.controller
        cmd = c.latest.get() if c is not None else None
        if cmd is None:
            self.reset()
            return
        self._show(cmd, c.cube_poses())

    def _show(self, cmd, cubes: dict) -> None:
        w = self.window
        c = w.controller
        grip, stop = cmd.gripper.position, c.finger_stop()
        # A held cube stops the fingers where they met it: drawn closing through it, the grasp
        # would look like a fault (the command itself goes on to the real gripper unchanged).
        w.session.show_command(cmd.q, grip if stop is None else min(grip, stop), cubes)
        if w.renderer is not None:
            real = None
            if not c.robot_output.simulated and (joints := c.robot_output.reported_joints()) is not None:
                real = dict(zip(c.loaded.profile.arm.joint_names, map(float, joints), strict=True))
            w.renderer.set_markers(target_pose=c.target, tcp_pose=w.session.tcp_pose(), real_joints=real)

    # --- Ctrl+drag ---------------------------------------------------------------------------
    def drag_started(self, point) -> None:
        c = self.window.controller
        if c is None:
            return
        target, hand = c.target, c.virtual.pose()
        if target is not None:
            self.window.twin_view.set_drag_height(float(target[0][2]))
        self._drag_from = None if hand is None else (np.asarray(point, float), np.asarray(hand[0], float))

    def drag_to(self, point) -> None:
        c = self.window.controller
        if c is None or self._drag_from is None:
            return
        start, hand = self._drag_from
        fire(c.virtual.move_to, hand + (np.asarray(point, float) - start))
