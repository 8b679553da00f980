"""A study event logged right after its phase's recording was asked for lands in that recording,
at the time it was logged: the event waits behind the recording's start (which may take a
while: a new writer process) instead of passing it and finding no recording."""

from __future__ import annotations

import time

import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.recording.channels import STUDY_EVENT
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.study.records import StudyEvent
from telesim_gui.core.teleop.client import TeleopClient
from telesim_gui.core.teleop.requests import RecordStudyEvent, StartRecording, StopRecording


def event(n: int, name: str) -> StudyEvent:
    return StudyEvent(n, "S1", "P01", "ur3", "ur3_t42", "vive", "task", name, float(n),
                      "2026-12-17T12:00:00+00:00")


@pytest.fixture(scope="module")
def client():
    c = TeleopClient(load_profile("ur3_t42", deep=False))
    c.start()
    try:
        assert c.wait_ready(120), c.error
        yield c
    finally:
        c.stop()


def test_events_sent_straight_after_the_start_are_in_the_recording_in_order(client, tmp_path):
    path = tmp_path / "phase.mcap"
    deadline = time.monotonic() + 60
    while client.latest.get() is None and time.monotonic() < deadline:
        client.poll(wait=0.05)
    before = client.latest.get().t
    started = client.submit(StartRecording(str(path)))  # not waited for, as the study dock does
    for n, name in enumerate(("phase_start", "pick", "place"), 1):
        client.submit(RecordStudyEvent(event(n, name)))
    stopped = client.submit(StopRecording())
    assert started.wait(60) == str(path)
    assert "recorded" in stopped.wait(60)
    recorded = [r for r in Recording(path) if r.topic == STUDY_EVENT]
    assert [r.value.event for r in recorded] == ["phase_start", "pick", "place"]
    # Stamped when they reached the pipeline: right after `before`, not when the start was done.
    assert all(before - 0.5 <= r.t <= before + 5.0 for r in recorded)
