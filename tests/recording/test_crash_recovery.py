"""A file cut mid-chunk (a crash) reads up to its last complete chunk, without raising."""

from __future__ import annotations

from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from telesim_gui.core.recording.channels import COMMAND, SAMPLE
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import PipelineTap

from .conftest import JOINTS, synthetic_cycle

CYCLES = 6000  # 12 s of a 500 Hz session: several chunks of CHUNK_BYTES


def _record(path):
    with SessionRecorder(path) as recorder:
        tap = PipelineTap(recorder, JOINTS)
        for k in range(CYCLES):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
    assert recorder.totals().dropped == 0
    return recorder


def test_a_file_cut_inside_a_chunk_reads_up_to_the_chunk_before(tmp_path):
    path = tmp_path / "whole.mcap"
    recorder = _record(path)
    with path.open("rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3
    data = path.read_bytes()
    cut_in = chunks[2]
    cut = path.with_name("cut.mcap")
    cut.write_bytes(data[:cut_in.chunk_start_offset + cut_in.chunk_length // 2])

    recording = Recording(cut)
    read = list(recording)  # must not raise
    assert not recording.complete and recording.start_ns == recorder.start_ns
    # Exactly the messages of the two complete chunks.
    with path.open("rb") as fh:
        whole = [r for r in StreamReader(fh, emit_chunks=True).records if isinstance(r, Chunk)]
    expected = sum(isinstance(r, Message) for chunk in whole[:2] for r in breakup_chunk(chunk))
    assert len(read) == expected > 0
    commands = [r for r in read if r.topic == COMMAND]
    assert [r.sequence for r in commands] == list(range(len(commands)))  # a prefix, nothing skipped


def test_cut_anywhere_never_raises(tmp_path):
    path = tmp_path / "whole.mcap"
    _record(path)
    data = path.read_bytes()
    for fraction in (0.0005, 0.01, 0.3, 0.77, 0.999):
        cut = tmp_path / f"cut{fraction}.mcap"
        cut.write_bytes(data[:max(int(len(data) * fraction), 8)])
        read = list(Recording(cut, {SAMPLE}))
        assert len(read) <= CYCLES
