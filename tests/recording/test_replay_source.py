"""`replay:FILE` plays a recording's samples back with their original timing."""

from __future__ import annotations

import time

import numpy as np
import pytest

from telesim_gui.core.devices.replay_source import ReplaySource
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.recording.channels import SAMPLE
from telesim_gui.core.recording.reader import RecordingUnreadable
from telesim_gui.core.recording.recorder import SessionRecorder

from .conftest import synthetic_cycle


class Watched(ReplaySource):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.seen = []

    def _publish(self, sample):
        self.seen.append(sample)
        super()._publish(sample)


def _recorded_samples(path, n=180):
    """n samples at an uneven ~90 Hz (a real tracker jitters), as a recording holds them."""
    rng = np.random.default_rng(7)
    received = 500.0 + np.cumsum(rng.uniform(0.006, 0.016, n))
    samples = []
    with SessionRecorder(path) as recorder:
        for k in range(n):
            sample, *_ = synthetic_cycle(k * 5)
            sample = type(sample)(**{**sample.__dict__, "received": float(received[k])})
            samples.append(sample)
            recorder.record(SAMPLE, received[k] - 500.0, sample)
    return samples


def test_replay_reproduces_the_samples_and_their_timing(tmp_path):
    path = tmp_path / "hand.mcap"
    recorded = _recorded_samples(path)
    source = Watched(path)
    source.connect()
    assert source.finished.wait(10.0)
    source.close()
    played = source.seen
    assert len(played) == len(recorded)
    for got, want in zip(played, recorded, strict=True):
        assert np.array_equal(got.position, want.position) and np.array_equal(got.orientation, want.orientation)
        assert (got.t, got.grip, got.engage, got.valid, got.frame) == (want.t, want.grip, want.engage, want.valid, want.frame)
    at = np.array([s.received for s in played]) - played[0].received
    meant = np.array([s.received for s in recorded]) - recorded[0].received
    late = at - meant
    assert np.all(late > -1e-3)  # never early
    # Thread wake-ups on a loaded 2-core VM: a few ms typically, tens at worst.
    assert np.median(np.abs(late)) < 0.004 and np.max(np.abs(late)) < 0.05
    assert source.status().state == "disconnected" and source.latest() is None  # the pipeline lets go


def test_open_source_knows_replay_and_refuses_what_is_not_a_recording(tmp_path):
    good = tmp_path / "hand.mcap"
    _recorded_samples(good, n=3)
    assert isinstance(open_source(f"replay:{good}", None, None), ReplaySource)
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    with pytest.raises(RecordingUnreadable, match="not an MCAP recording"):
        open_source(f"replay:{text}", None, None)
    with pytest.raises(ValueError, match="cannot be read"):
        open_source(f"replay:{tmp_path / 'missing.mcap'}", None, None)
    no_samples = tmp_path / "commands-only.mcap"
    with SessionRecorder(no_samples):
        pass
    with pytest.raises(ValueError, match="no pose samples"):
        open_source(f"replay:{no_samples}", None, None)


def test_close_stops_a_replay_at_once(tmp_path):
    path = tmp_path / "hand.mcap"
    _recorded_samples(path)
    source = ReplaySource(path)
    source.connect()
    time.sleep(0.2)
    began = time.monotonic()
    source.close()
    assert time.monotonic() - began < 0.5 and source.played < 180
