"""`recording repair`: a file without its summary — cut inside a chunk, or ending in a
checkpoint's provisional Footer — is rewritten with a fresh one, keeping exactly the messages of
its whole chunks; a complete file is left alone; a live recording, a non-recording and a place
that cannot be written are one line each, exit 2. Replay repairs a killed session's file first."""

from __future__ import annotations

import pytest
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from telesim_gui.commands.recording import repair as repair_command
from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.durable import END, RecordingBusy
from telesim_gui.core.recording.reader import Recording, RecordingUnreadable
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.repair import has_summary, repair
from telesim_gui.core.recording.taps import PipelineTap
from telesim_gui.core.recording.timeline import ReplayTimeline

from .conftest import JOINTS, synthetic_cycle

CYCLES = 4000  # 8 s at 500 Hz: several chunks


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    path = tmp_path_factory.mktemp("repair") / "whole.mcap"
    with SessionRecorder(path, {"robot": "ur3_t42"}) as recorder:
        tap = PipelineTap(recorder, JOINTS)
        for k in range(CYCLES):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
    with path.open("rb") as fh:
        chunks = [r for r in StreamReader(fh, emit_chunks=True).records if isinstance(r, Chunk)]
    with path.open("rb") as fh:
        index = sorted(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 4
    return path, chunks, index


def _messages_in(chunks) -> int:
    return sum(isinstance(r, Message) for chunk in chunks for r in breakup_chunk(chunk))


def _read_both_ways(path) -> int:
    with path.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        seeking = sum(1 for _ in reader.iter_messages())
    with path.open("rb") as fh:
        linear = sum(1 for _ in NonSeekingReader(fh).iter_messages())
    assert summary is not None and summary.statistics.message_count == seeking == linear
    assert len(summary.chunk_indexes) > 0  # indexed again: readers can seek
    return seeking


def test_a_file_cut_inside_a_chunk_gets_a_summary_and_keeps_its_whole_chunks(whole, tmp_path):
    path, chunks, index = whole
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:index[3].chunk_start_offset + index[3].chunk_length // 2])
    with cut.open("rb") as fh, pytest.raises(Exception):  # noqa: B017 - what the mcap library does
        sum(1 for _ in make_reader(fh).iter_messages())
    result = repair(cut)
    assert result.repaired and result.dropped_bytes > 0 and result.skipped_chunks == 0
    assert _read_both_ways(cut) == result.messages == _messages_in(chunks[:3])
    commands = [r for r in Recording(cut, {COMMAND})]
    assert [r.sequence for r in commands] == list(range(len(commands)))  # a prefix, in order
    assert result.first_s == 0.0 and result.last_s == pytest.approx(commands[-1].t, abs=0.01)
    assert "repaired" in result.line() and str(cut) in result.line()


def test_a_killed_recorders_file_ending_in_a_provisional_footer_is_indexed_again(whole, tmp_path):
    path, chunks, index = whole
    killed = tmp_path / "killed.mcap"  # what a checkpoint leaves: whole chunks, then DataEnd+Footer
    killed.write_bytes(path.read_bytes()[:index[2].chunk_start_offset] + END)
    assert not has_summary(killed)
    result = repair(killed)
    assert result.repaired and result.dropped_bytes == 0
    assert _read_both_ways(killed) == _messages_in(chunks[:2])
    assert has_summary(killed)


def test_a_damaged_chunk_in_the_middle_is_skipped_and_the_later_ones_kept(whole, tmp_path):
    path, chunks, index = whole
    data = bytearray(path.read_bytes()[:index[-1].chunk_start_offset])  # no summary: a cut file
    middle = index[1].chunk_start_offset + index[1].chunk_length - 100
    data[middle] ^= 0xFF  # a flipped bit in the compressed data of chunk 2
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    result = repair(damaged)
    assert result.skipped_chunks == 1
    kept = _messages_in([chunks[0], *chunks[2:-1]])
    assert _read_both_ways(damaged) == kept == result.messages


def test_a_complete_file_is_left_alone(whole, tmp_path, capsys):
    path, *_ = whole
    before = path.read_bytes()
    assert repair_command(path) == 0
    assert path.read_bytes() == before
    assert capsys.readouterr().out.strip() == f"{path}: complete (it has its summary); nothing to repair"


def test_out_writes_the_repaired_copy_elsewhere_and_keeps_the_original(whole, tmp_path, capsys):
    path, chunks, index = whole
    cut = tmp_path / "cut.mcap"
    original = path.read_bytes()[:index[2].chunk_start_offset + 30]
    cut.write_bytes(original)
    out = tmp_path / "mended.mcap"
    assert repair_command(cut, out) == 0
    assert cut.read_bytes() == original
    assert _read_both_ways(out) == _messages_in(chunks[:2])
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{out}: repaired: ") and "\n" not in line


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    assert repair_command(text) == 2
    assert capsys.readouterr().err.strip() == f"{text}: not an MCAP recording"
    missing = tmp_path / "missing.mcap"
    assert repair_command(missing) == 2
    assert capsys.readouterr().err.strip() == f"{missing}: cannot be read (No such file or directory)"
    with pytest.raises(RecordingUnreadable):
        repair(missing)


def test_a_recording_still_being_written_is_refused(tmp_path, capsys):
    path = tmp_path / "live.mcap"
    with SessionRecorder(path) as recorder:
        PipelineTap(recorder, JOINTS).cycle(*_args(0))
        with pytest.raises(RecordingBusy):
            repair(path)
        assert repair_command(path) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"{path}: is being recorded right now") and "\n" not in err
    assert sum(1 for _ in Recording(path, {COMMAND})) == 1  # the live recording was not touched


def test_a_target_that_cannot_be_written_says_where_and_what_to_do(whole, tmp_path, capsys):
    path, _, index = whole
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:index[1].chunk_start_offset + 10])
    out = tmp_path / "no-such-folder" / "x.mcap"
    assert repair_command(cut, out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{out}: cannot be written (No such file or directory)") and "\n" not in err
    assert not list(tmp_path.glob(".*repairing*"))  # no half-written file left behind


def test_replay_repairs_a_killed_sessions_file_and_says_so(whole, tmp_path):
    path, chunks, index = whole
    killed = tmp_path / "killed.mcap"
    killed.write_bytes(path.read_bytes()[:index[3].chunk_start_offset] + END)
    timeline = ReplayTimeline.load(killed)
    assert has_summary(killed)  # Foxglove and make_reader can seek in it now
    assert timeline.warning and "repaired" in timeline.warning and str(killed) in timeline.warning
    assert "\n" not in timeline.warning
    commands = sum(1 for chunk in chunks[:3] for r in breakup_chunk(chunk)
                   if isinstance(r, Message) and r.channel_id == _command_channel(path))
    assert len(timeline.command_t) == commands


def _command_channel(path) -> int:
    with path.open("rb") as fh:
        return next(c.id for c in make_reader(fh).get_summary().channels.values() if c.topic == COMMAND)


def _args(k):
    sample, target, cmd, times = synthetic_cycle(k)
    return cmd, sample, target, times
