"""Round trip: a scripted run through the real pipeline, recorded, read back with the mcap reader."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from mcap.reader import make_reader

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.motion.pipeline import MotionPipeline
from telesim_gui.core.motion.runner import PipelineRunner
from telesim_gui.core.recording.channels import CHANNELS, COMMAND, LOG, SAMPLE, TARGET, TIMING
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.taps import runner_sink

from .conftest import SpyRecorder


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    loaded = load_profile("ur3_t42", deep=False)
    pipeline = MotionPipeline(loaded)
    source = open_source("script:figure8", loaded.profile, pipeline.kin.tcp_pose(pipeline.kin.home))
    recorder = SpyRecorder(path, {"robot": loaded.label})
    runner = PipelineRunner(pipeline, source)
    runner.sinks.append(runner_sink(recorder, pipeline, lambda: runner.source.latest()))
    source.connect()
    runner.run_for(2.0)
    source.close()
    recorder.close()
    pipeline.close()
    assert runner.error is None and recorder.error is None
    return path, recorder, runner


def test_the_mcap_reader_counts_what_the_recorder_wrote(recorded):
    path, recorder, runner = recorded
    with path.open("rb") as fh:
        reader = make_reader(fh)
        schemas = {c.topic: reader.get_summary().schemas[c.schema_id].name
                   for c in reader.get_summary().channels.values()}
        fh.seek(0)
        per_topic = Counter(channel.topic for _, channel, _ in make_reader(fh).iter_messages())
    counts = recorder.counts()
    assert set(schemas) == set(CHANNELS)
    assert schemas[SAMPLE] == schemas[TARGET] == "foxglove.PoseInFrame" and schemas[LOG] == "foxglove.Log"
    for topic, c in counts.items():
        assert c.dropped == 0 and c.received == c.written == per_topic.get(topic, 0), topic
    assert counts[COMMAND].written == counts[TIMING].written == runner.cycles > 900
    assert counts[SAMPLE].written > 150  # the script's 90 Hz over 2 s
    assert counts[TARGET].written > 0 and counts[LOG].written >= 1  # engaged, and "not engaged" at first


def test_values_read_back_equal_what_was_sent(recorded):
    path, recorder, _ = recorded
    read = list(Recording(path))
    assert len(read) == len(recorder.sent)
    by_topic: dict[str, list] = {}
    for r in read:
        by_topic.setdefault(r.topic, []).append(r)
    for topic, items in by_topic.items():
        assert [r.sequence for r in items] == list(range(len(items))), topic  # nothing missing
    sent = {topic: [(t, v) for tp, t, v in recorder.sent if tp == topic] for topic in CHANNELS}
    for r, (t, s) in zip(by_topic[SAMPLE], sent[SAMPLE], strict=True):
        got = r.value
        assert r.t == pytest.approx(t, abs=1e-9)
        assert np.array_equal(got.position, s.position) and np.array_equal(got.orientation, s.orientation)
        assert (got.t, got.received, got.grip, got.engage, got.valid, got.frame) == \
               (s.t, s.received, s.grip, s.engage, s.valid, s.frame)
    for r, (_, v) in zip(by_topic[COMMAND], sent[COMMAND], strict=True):
        got, c = r.value, v.command
        assert got.t == c.t and np.array_equal(got.q, c.q) and got.engaged == c.engaged
        assert got.hold_reason == c.hold_reason and got.gripper == c.gripper
        assert got.joint_names == v.joint_names and len(got.joint_names) == 6
    for r, (_, v) in zip(by_topic[TARGET], sent[TARGET], strict=True):
        assert np.array_equal(r.value.position, v.position)
    for r, (_, v) in zip(by_topic[TIMING], sent[TIMING], strict=True):
        assert r.value == v


def test_the_file_says_it_is_complete_and_when_it_began(recorded):
    path, recorder, _ = recorded
    recording = Recording(path)
    list(recording)
    assert recording.complete
    assert recording.start_ns == recorder.start_ns and recording.metadata["robot"] == "ur3_t42"
