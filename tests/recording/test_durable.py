"""While a recorder runs, the file on disk is a whole MCAP file after every checkpoint: a copy
taken at any moment (what a SIGKILL or a power cut would leave) is read by the mcap library's
make_reader and its non-seeking reader, holding what was recorded up to about FLUSH_S before.
A second recorder on the same file is refused instead of wiping it, and a disk that fills up
leaves the file readable up to its last checkpoint."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import NonSeekingReader, make_reader

from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.recorder import FLUSH_S, SessionRecorder
from telesim_gui.core.recording.repair import has_summary
from telesim_gui.core.recording.taps import PipelineTap

from .conftest import JOINTS, synthetic_cycle

REPO = Path(__file__).resolve().parents[2]


def _copy_read(path, copy):
    """The file as it is on disk right now, read both ways: (make_reader's, non-seeking's) counts."""
    copy.write_bytes(path.read_bytes())
    with copy.open("rb") as fh:
        seeking = sum(1 for _ in make_reader(fh).iter_messages())
    with copy.open("rb") as fh:
        linear = sum(1 for _ in NonSeekingReader(fh).iter_messages())
    return seeking, linear


def _read_whole(path) -> Recording:
    recording = Recording(path)
    assert sum(1 for _ in recording) > 0
    return recording


def _wait(predicate, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_the_file_of_a_running_recorder_reads_whole_at_every_moment(tmp_path):
    path, copy = tmp_path / "live.mcap", tmp_path / "copy.mcap"
    recorder = SessionRecorder(path, {"robot": "ur3_t42"})
    try:
        assert _copy_read(path, copy) == (0, 0)  # just opened: already a readable (empty) file
        tap = PipelineTap(recorder, JOINTS)
        for k in range(1500):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
        handed = recorder.totals().received
        # Within a checkpoint or two (FLUSH_S each) all of it is on disk, the file still open.
        assert _wait(lambda: _copy_read(path, copy) == (handed, handed), timeout=20 * FLUSH_S + 10)
        assert not has_summary(copy) and not _read_whole(copy).complete  # no summary until close
        for k in range(1500, 1600):  # more, and a copy taken at once: whole, if not all of it yet
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
        seeking, linear = _copy_read(path, copy)
        assert seeking == linear and handed <= seeking <= recorder.totals().received
        commands = [r.value.t for r in Recording(copy, {COMMAND})]
        assert commands == sorted(commands) and commands[:1] == [0.0]
    finally:
        recorder.close()
    assert recorder.error is None
    with path.open("rb") as fh:
        reader = make_reader(fh)
        assert reader.get_summary().statistics.message_count == recorder.totals().written
    assert _read_whole(path).complete


def test_a_second_recorder_on_the_same_file_is_refused_and_the_first_goes_on(tmp_path):
    path = tmp_path / "one.mcap"
    with SessionRecorder(path) as first:
        tap = PipelineTap(first, JOINTS)
        for k in range(300):
            tap.cycle(*_cycle_args(k))
        with pytest.raises(OSError, match="another recording is writing it"):
            SessionRecorder(path)
        for k in range(300, 600):
            tap.cycle(*_cycle_args(k))
    assert first.error is None
    assert sum(1 for r in Recording(path, {COMMAND})) == 600  # nothing wiped by the refused one


def test_a_recorder_can_write_a_file_again_once_the_first_is_closed(tmp_path):
    path = tmp_path / "again.mcap"
    with SessionRecorder(path) as first:
        PipelineTap(first, JOINTS).cycle(*_cycle_args(0))
    with SessionRecorder(path) as second:
        tap = PipelineTap(second, JOINTS)
        for k in range(10):
            tap.cycle(*_cycle_args(k))
    assert sum(1 for r in Recording(path, {COMMAND})) == 10  # the new recording, from the start


def _cycle_args(k):
    sample, target, cmd, times = synthetic_cycle(k)
    return cmd, sample, target, times


FULL_DISK = """
import resource, signal, sys, time
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import PipelineTap
from tests.recording.conftest import JOINTS, synthetic_cycle

signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
recorder = SessionRecorder(sys.argv[1])
tap = PipelineTap(recorder, JOINTS)
k = 0
deadline = time.monotonic() + 60
while recorder.error is None and time.monotonic() < deadline:
    for _ in range(5):  # about 500 cycles a second, as a session makes them
        sample, target, cmd, times = synthetic_cycle(k)
        tap.cycle(cmd, sample, target, times)
        k += 1
    time.sleep(0.01)
recorder.close()
print(recorder.error)
"""


def test_a_disk_that_fills_up_leaves_the_recording_readable_to_its_last_checkpoint(tmp_path):
    """A real write failure: the file size limit (RLIMIT_FSIZE) of a child process stands in for
    a full disk; the recorder fails, says why, and the file still ends in a whole Footer."""
    path = tmp_path / "full.mcap"
    done = subprocess.run([sys.executable, "-c", FULL_DISK, str(path)], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert "File too large" in done.stdout  # recorder.error: EFBIG, said in words
    assert path.stat().st_size <= 200_000
    with path.open("rb") as fh:
        seeking = sum(1 for _ in make_reader(fh).iter_messages())
    assert seeking > 100
