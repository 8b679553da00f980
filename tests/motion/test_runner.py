"""PipelineRunner: one command per slot on an absolute grid, computed early when a sample comes."""

from __future__ import annotations

import numpy as np

from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.motion.runner import PipelineRunner


def test_one_command_per_slot_and_samples_answered_before_their_slot(pipeline):
    pipeline.reset()
    home_p, home_q = pipeline.kin.tcp_pose(pipeline.kin.home)
    source = open_source("script:figure8", pipeline.profile, (home_p, home_q))
    commands = []
    released = []

    def sink(cmd):
        commands.append(cmd)
        released.append(runner.clock() - runner.started_at)

    runner = PipelineRunner(pipeline, source, sinks=[sink])
    source.connect()
    runner.run_for(1.0)
    assert runner.error is None
    slots = np.array([c.t for c in commands]) / pipeline.dt
    assert np.allclose(slots, np.round(slots), atol=1e-6)  # every command is for a slot's time
    steps = np.diff(np.round(slots))
    assert np.all(steps >= 1)  # never two commands for one slot (how many are missed is `bench`'s to say)
    early = np.array([c.t for c in commands]) - np.array(released)
    # No command leaves more than one period before its slot, and some leave before it: those
    # answered a sample the moment it came (a runner that waits for each tick never does).
    assert early.max() <= pipeline.dt + 1e-3
    assert np.sum(early > 0) >= 3
