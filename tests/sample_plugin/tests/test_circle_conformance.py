"""The circle source keeps telesim-gui's pose source contract: every check of the conformance
suite is inherited; the last test is this plug-in's own."""

from __future__ import annotations

import numpy as np
from telesim_circle.source import CircleSource

from telesim_gui.testing.conformance import PoseSourceConformance, home_tcp


class TestCircleSource(PoseSourceConformance):
    SPEC = "circle?radius=0.05&period=2"
    BAD_SPECS = {"circle?radius=0": "radius", "circle?radius=1": "radius", "circle?period=-1": "period",
                 "circle?rate=0": "rate"}

    def test_the_hand_stays_on_its_circle(self):
        source, _ = self.connected()
        assert isinstance(source, CircleSource)
        sample = self.first_sample(source)
        home, _ = home_tcp()
        centre = home + np.array([-0.05, 0.0, 0.0])
        assert abs(np.linalg.norm(sample.position - centre) - 0.05) < 1e-9
        assert sample.position[2] == home[2]
