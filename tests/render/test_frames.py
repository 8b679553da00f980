"""The shared-memory frame ring: round trips, seqlock, cleanup, and no torn frame across processes."""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
import pytest

from telesim_gui.render.frames import FrameRing


@pytest.fixture
def ring():
    r = FrameRing.create(64, 48)
    yield r
    r.close()


def test_nothing_to_read_before_the_first_frame(ring):
    assert ring.read() is None
    assert ring.latest_seq == 0


def test_round_trip_drops_alpha_and_numbers_frames(ring):
    rgba = np.zeros((48, 64, 4), np.uint8)
    rgba[..., 0], rgba[..., 1], rgba[..., 2], rgba[..., 3] = 10, 20, 30, 255
    assert ring.publish(rgba, ticket=7) == 1
    frame = ring.read()
    assert frame.seq == 1 and frame.ticket == 7
    assert frame.image.shape == (48, 64, 3)
    assert (frame.image == (10, 20, 30)).all()
    rgba[..., 0] = 99
    assert ring.publish(rgba, ticket=8) == 2
    assert ring.read().image[0, 0, 0] == 99


def test_newer_than_skips_the_copy_when_nothing_is_new(ring):
    ring.publish(np.zeros((48, 64, 3), np.uint8))
    assert ring.read(newer_than=1) is None
    assert ring.read(newer_than=0).seq == 1


def test_the_copy_is_private(ring):
    ring.publish(np.full((48, 64, 3), 5, np.uint8))
    image = ring.read().image
    ring.publish(np.full((48, 64, 3), 6, np.uint8))
    assert (image == 5).all()


def test_a_slot_being_written_is_never_handed_out(ring):
    ring.publish(np.full((48, 64, 3), 5, np.uint8))
    ring._meta[1, 0] += 1  # frame 1's slot, as if the writer were half-way through it
    assert ring.read() is None
    ring._meta[1, 0] += 1
    assert ring.read().seq == 1


def test_writer_can_keep_numbering_across_rings(ring):
    assert ring.publish(np.zeros((48, 64, 3), np.uint8), seq=41) == 41
    assert ring.read().seq == 41


def test_close_unlinks_the_block_and_is_idempotent():
    r = FrameRing.create(8, 8)
    path = Path("/dev/shm") / r.name
    assert path.exists()
    r.close()
    r.close()
    assert not path.exists()


def test_attach_refuses_a_block_that_is_not_a_ring():
    from multiprocessing import shared_memory

    shm = shared_memory.SharedMemory(create=True, size=4096)
    try:
        with pytest.raises(ValueError, match="not a frame ring"):
            FrameRing.attach(shm.name)
    finally:
        shm.close()
        shm.unlink()


def _fill_frames(name: str, seconds: float) -> None:
    """Writer process: every frame is one flat value tied to its number, so a torn one shows."""
    ring = FrameRing.attach(name)
    image = np.empty((ring.height, ring.width, 3), np.uint8)
    end = time.monotonic() + seconds
    seq = 0
    while time.monotonic() < end:
        seq += 1
        image.fill(seq % 251)
        ring.publish(image, seq=seq)
    ring.close()


def test_no_torn_frame_while_another_process_writes_flat_out():
    ring = FrameRing.create(1280, 720)  # big frames: long copies, so the writer laps the reader
    try:
        writer = mp.get_context("spawn").Process(target=_fill_frames, args=(ring.name, 1.0))
        writer.start()
        reads, seqs = 0, set()
        while writer.is_alive() or reads == 0:
            frame = ring.read()
            if frame is None:
                continue
            lo, hi = frame.image.min(), frame.image.max()
            assert lo == hi == frame.seq % 251, f"torn frame {frame.seq}: values {lo}..{hi}"
            reads += 1
            seqs.add(frame.seq)
        writer.join(5)
        assert writer.exitcode == 0
        assert len(seqs) > 20  # the reader really did see many different frames go by
    finally:
        ring.close()
