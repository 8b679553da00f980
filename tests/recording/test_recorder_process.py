"""The recording written in a process of its own (core/recording/recorder_process.py): the same
file as the in-process recorder, its faults said as the in-process one says them, a caller that
never waits even when the writer is frozen, and a file finished even when the caller is killed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from telesim_gui.core.recording import writer_start
from telesim_gui.core.recording.channels import COMMAND, STUDY_EVENT
from telesim_gui.core.recording.durable import RecordingBusy
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.recorder_process import RecorderProcess, open_session_recorder
from telesim_gui.core.recording.repair import has_summary
from telesim_gui.core.recording.taps import PipelineTap, record_study_event
from telesim_gui.core.study.records import StudyEvent

from .conftest import JOINTS, synthetic_cycle

CYCLES = 600


def feed(recorder, cycles: int = CYCLES) -> None:
    tap = PipelineTap(recorder, JOINTS)
    for k in range(cycles):
        sample, target, cmd, times = synthetic_cycle(k)
        tap.cycle(cmd, sample, target, times)


def read_back(path) -> list[tuple]:
    return [(r.topic, round(r.t, 9), r.sequence, repr(r.value)) for r in Recording(path)]


def test_the_file_is_the_one_the_in_process_recorder_writes(tmp_path):
    here, there = tmp_path / "here.mcap", tmp_path / "there.mcap"
    with SessionRecorder(here, {"robot": "ur3_t42"}) as a:
        feed(a)
    b = RecorderProcess(there, {"robot": "ur3_t42"})
    feed(b)
    b.close()
    assert b.error is None
    assert b.totals() == a.totals() and b.totals().dropped == 0
    assert b.counts() == a.counts()
    assert read_back(there) == read_back(here)
    recording = Recording(there)
    list(recording)
    assert recording.complete and recording.metadata["robot"] == "ur3_t42"
    assert "recorded" in b.summary() and str(there) in b.summary()


def test_a_file_that_cannot_be_made_is_an_oserror_naming_it(tmp_path):
    with pytest.raises(OSError) as caught:
        RecorderProcess(tmp_path / "no such folder" / "x.mcap")
    assert caught.value.strerror and "no such folder" in str(caught.value.filename)


def test_a_file_another_recorder_writes_is_busy(tmp_path):
    path = tmp_path / "one.mcap"
    first = RecorderProcess(path)
    try:
        with pytest.raises(RecordingBusy):
            RecorderProcess(path)
    finally:
        first.close()
    assert first.error is None and has_summary(path)


def test_a_frozen_writer_never_holds_up_the_caller_and_loses_nothing(tmp_path):
    path = tmp_path / "frozen.mcap"
    recorder = RecorderProcess(path)
    os.kill(recorder._writer.process.pid, signal.SIGSTOP)  # as a swapped-out or stalled writer
    try:
        feed(recorder, 3000)  # far more than the pipe holds: would hang here if record() waited
        assert recorder.queued < 300 and len(recorder._pending) > writer_start.PIPE_BYTES // 2
    finally:
        os.kill(recorder._writer.process.pid, signal.SIGCONT)
    recorder.close()
    assert recorder.error is None and recorder.totals().dropped == 0
    assert recorder.totals().written == recorder.totals().received > 3 * 3000


def test_a_writer_that_dies_is_said_and_what_follows_is_counted_dropped(tmp_path):
    recorder = RecorderProcess(tmp_path / "dies.mcap")
    feed(recorder, 100)
    recorder._writer.process.kill()
    recorder._writer.process.join(10)
    deadline = time.monotonic() + 10
    while recorder.error is None and time.monotonic() < deadline:
        feed(recorder, 50)
        time.sleep(0.01)
    assert "writer" in recorder.error
    recorder.close()  # returns: nothing left to wait for
    total = recorder.totals()
    assert total.dropped > 0 and total.received >= total.written + total.dropped


def test_killed_mid_session_the_writer_still_finishes_the_file(tmp_path):
    path = tmp_path / "killed.mcap"
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(os.path.dirname(os.path.dirname(__file__)))!r})
        from recording.conftest import JOINTS, synthetic_cycle
        from telesim_gui.core.recording.recorder_process import RecorderProcess
        from telesim_gui.core.recording.taps import PipelineTap

        if __name__ == "__main__":
            recorder = RecorderProcess({str(path)!r})
            tap = PipelineTap(recorder, JOINTS)
            for k in range(100000):
                sample, target, cmd, times = synthetic_cycle(k)
                tap.cycle(cmd, sample, target, times)
                if k == 1000:
                    print("recording", flush=True)
                time.sleep(0.002)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                             cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
    try:
        assert child.stdout.readline().strip() == "recording"
        child.send_signal(signal.SIGKILL)
        child.wait(10)
        deadline = time.monotonic() + 20
        while not has_summary(path) and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:
        if child.poll() is None:
            child.kill()
    assert has_summary(path)  # the writer read end of file and closed the recording itself
    recording = Recording(path)
    commands = [r for r in recording if r.topic == COMMAND]
    # What a kill loses on this side: the values not yet pumped (PUMP_S, a couple of cycles).
    assert recording.complete and len(commands) >= 990


def test_the_standby_is_handed_out_and_replaced(tmp_path):
    writer_start.prepare_standby()
    standby = writer_start._standby
    recorder = open_session_recorder(tmp_path / "standby.mcap")
    try:
        assert isinstance(recorder, RecorderProcess) and recorder._writer is standby
        assert writer_start._standby is not None and writer_start._standby is not standby
    finally:
        recorder.close()
        writer_start.close_standby()
    assert writer_start._standby is None


def test_a_study_event_is_recorded_at_the_time_it_is_given(tmp_path):
    path = tmp_path / "event.mcap"
    recorder = RecorderProcess(path)
    record_study_event(recorder, 12.5, StudyEvent(1, "S1", "P01", "ur3", "ur3_t42", "vive", "task", "pick", 12.5,
                                                  "2026-12-17T12:00:00+00:00"))
    recorder.close()
    events = [r for r in Recording(path) if r.topic == STUDY_EVENT]
    assert [(round(r.t, 6), r.value.event) for r in events] == [(12.5, "pick")]
