"""The conformance suite against the sources that are parts of a session: the virtual
controller and the autopilot, built from the session's pieces (DriverContext) as the session
builds them."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np

from telesim_gui.core.devices.virtual_controller import VirtualController
from telesim_gui.core.task.task_twin import TaskTwin
from telesim_gui.testing.conformance import PoseSourceConformance, driver_context, home_tcp


class TestVirtualController(PoseSourceConformance):
    SPEC = "virtual"

    def stand_in(self):
        return contextlib.closing(VirtualController(*home_tcp()))

    def context(self):
        return dataclasses.replace(driver_context(), virtual=self.device)


class TestAutopilot(PoseSourceConformance):
    SPEC = "autopilot"
    WAIT_S = 30.0  # it plans its first cube before the hand moves; the hand speaks meanwhile

    @classmethod
    def setup_class(cls):
        # The session's task twin (a PyBullet world), built once for the class, as a session
        # builds it once for all the sources it connects.
        from telesim_gui.core.config.registry import load_profile

        cls.loaded = load_profile("ur3_t42", deep=False)
        cls.task = TaskTwin(cls.loaded)

    @classmethod
    def teardown_class(cls):
        cls.task.close()

    def context(self):
        home = np.array(self.loaded.profile.arm.home, dtype=float)
        return dataclasses.replace(driver_context(), loaded=self.loaded, task=self.task, arm_q=lambda: home)
