"""The built-in scripts through the real pipeline on a fake clock, audited independently."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.bench.audit import CommandAudit
from telesim_gui.core.devices.sources import open_source

from .conftest import Driver


@pytest.fixture(scope="module")
def audit(ur3):
    a = CommandAudit(ur3, 500.0)
    yield a
    a.close()


def drive(pipeline, name, seconds):
    source = open_source(f"script:{name}", pipeline.profile, pipeline.kin.tcp_pose(pipeline.kin.home))
    source.start = 0.0
    return Driver(pipeline, lambda t: source.sample_at(int(round(t * 90)))).run(seconds), source


@pytest.mark.parametrize("name", ["fast-figure8", "through-plane", "beyond-reach", "wrist-singularity", "jumps",
                                  "nan-burst", "dropout"])
def test_hostile_scripts_release_no_violation(fresh, audit, name):
    cmds, _ = drive(fresh, name, 4.0)
    report = audit.audit(cmds)
    assert report.violations == 0, report.examples
    assert sum(c.engaged for c in cmds) > 300  # the arm really was driven, not just held


def test_through_plane_slows_in_the_band_then_holds_with_a_reason(fresh, audit):
    cmds, _ = drive(fresh, "through-plane", 6.0)
    held = [c for c in cmds if c.engaged and c.hold_reason]
    assert held and all("table" in c.hold_reason for c in held)
    # TCP height over time: it goes down, slows before the table, and stops above it.
    z = np.array([audit.tcp(c.q)[0][2] for c in cmds[::10]])
    speed = -np.diff(z) / (10 * fresh.dt)
    top = fresh.profile.task.table.top_z
    assert z.min() > top  # never reaches the table top
    # The fingertips reach 4.5 cm below the TCP; the table plane's slow band is 3 cm.
    far, near = speed[z[1:] > top + 0.10], speed[(z[1:] < top + 0.07) & (speed > 1e-4)]
    assert far.max() > 0.08  # following the hand at ~0.1 m/s while far from the table
    assert near.size >= 3 and near[-3:].mean() < 0.3 * far.max()  # it slows down on the way in
    assert np.all(np.diff(near) < 0.01)  # smoothly: no speed-up once inside the band


def test_fast_figure8_is_slowed_to_the_caps_not_frozen(fresh):
    cmds, _ = drive(fresh, "fast-figure8", 3.0)
    q = np.array([c.q for c in cmds])
    v = np.abs(np.diff(q, axis=0)) / fresh.dt
    caps = np.array([j.velocity for j in fresh.profile.arm.joints])
    assert (v <= caps * (1 + 1e-6)).all()
    assert (v.max(axis=0) > 0.5 * caps).any()  # it moves at the caps, it does not give up


def test_beyond_reach_tracks_as_close_as_it_can_without_stalling(fresh, audit):
    cmds, source = drive(fresh, "beyond-reach", 8.0)
    positions = [audit.tcp(c.q)[0] for c in cmds[::50]]
    reach = [np.linalg.norm(p_[:2] - np.array(fresh.profile.model.base.xyz[:2])) for p_ in positions]
    assert max(reach) > reach[0] + 0.1  # it went outwards as far as the arm allows
    assert all(np.all(np.isfinite(c.q)) for c in cmds)
    # At the edge it stays there (tracking the unreachable target as closely as it can).
    tail = np.array([c.q for c in cmds[-500:]])
    assert np.abs(np.diff(tail, axis=0)).max() < 0.01


def test_wrist_singularity_gives_no_joint_velocity_spike(fresh):
    cmds, _ = drive(fresh, "wrist-singularity", 8.3)
    q = np.array([c.q for c in cmds])
    a = np.abs(np.diff(q, n=2, axis=0)) / fresh.dt**2
    caps = np.array([j.acceleration for j in fresh.profile.arm.joints])
    assert (a <= caps * (1 + 1e-6) + 1e-9).all()


def test_jumps_disengage_and_reengage_without_moving_the_arm(fresh):
    cmds, _ = drive(fresh, "jumps", 3.5)
    jump_holds = [c for c in cmds if "jump" in c.hold_reason]
    assert jump_holds
    assert fresh.counters.jumps >= 1
    # While the tracker is 20 cm away the arm does not go there.
    assert max(np.abs(b.q - a.q).max() for a, b in zip(jump_holds, jump_holds[1:], strict=False)) < 0.01
