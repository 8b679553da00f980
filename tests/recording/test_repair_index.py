"""A repaired recording carries the replay index (core/recording/repair.py): the next replay
opens it from the index, and the index holds what reading the kept messages one by one gives —
the commands, the cycle times, the cameras' frame times."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader

from telesim_gui.core.recording.camera_channel import CameraImage, camera_topic, read_camera_frames
from telesim_gui.core.recording.durable import END
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.repair import repair
from telesim_gui.core.recording.replay_index import INDEX_NAME
from telesim_gui.core.recording.taps import PipelineTap
from telesim_gui.core.recording.timeline import ReplayTimeline

from .conftest import JOINTS, synthetic_cycle

CYCLES = 3000  # 6 s at 500 Hz: several chunks


def _killed_recording(tmp_path):
    """A recording with a camera, cut after its third chunk as a killed recorder leaves it."""
    whole = tmp_path / "whole.mcap"
    with SessionRecorder(whole, {"robot": "ur3_t42"}) as recorder:
        tap = PipelineTap(recorder, JOINTS)
        for k in range(CYCLES):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
            if k % 17 == 0:
                recorder.record(camera_topic("front"), k / 500, CameraImage("front", b"\xff\xd8jpeg", "jpeg", k, 8, 8))
    with whole.open("rb") as fh:
        chunks = [fh.tell() for r in StreamReader(fh, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) >= 4
    killed = tmp_path / "killed.mcap"
    killed.write_bytes(whole.read_bytes()[:chunks[2]] + END)
    return killed


def _attachments(path) -> list[str]:
    with path.open("rb") as fh:
        return [a.name for a in make_reader(fh).get_summary().attachment_indexes]


def test_a_repaired_recording_opens_from_its_index_with_what_a_scan_reads(tmp_path):
    killed = _killed_recording(tmp_path)
    scanned = tmp_path / "scanned.mcap"
    scanned.write_bytes(killed.read_bytes())
    result = repair(killed)
    assert result.repaired and result.indexed and "replay index" in result.line()
    assert _attachments(killed) == [INDEX_NAME]

    from_index = ReplayTimeline.load(killed)
    assert from_index.indexed, "opened from the index, not message by message"
    # The same file read message by message (repaired by replay, then its index not used):
    by_scan = ReplayTimeline(scanned)
    by_scan._scan(None)
    assert len(from_index.command_t) == len(by_scan.command_t) > 0
    for name in ("command_t", "command_q", "cycle_s", "target_t", "target_p"):
        assert np.array_equal(getattr(from_index, name), getattr(by_scan, name)), name
    assert set(from_index.cameras) == {"front"}
    frames = from_index.cameras["front"].frame_ns
    kept = [round(t * 1e9) for _, t, _ in read_camera_frames(killed)]
    assert len(frames) == len(kept) > 0 and np.allclose(frames, kept, atol=1)


def test_repairing_twice_keeps_one_index(tmp_path):
    killed = _killed_recording(tmp_path)
    repair(killed)
    cut = killed.read_bytes()
    again = tmp_path / "again.mcap"
    again.write_bytes(cut[:len(cut) // 2] + END)  # cut once more, after the index's chunk or before
    repair(again)
    assert _attachments(again).count(INDEX_NAME) <= 1
