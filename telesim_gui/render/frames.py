"""A ring of RGB frames in shared memory: one writer (the renderer process), any readers.

The writer never waits for a reader and a reader never waits for the writer. Each slot has a
seqlock counter (odd while the slot is being written); a reader copies the newest slot and
keeps the copy only if the counter was even and unchanged around the copy, so it never hands
out a torn frame. With three slots the writer is almost always filling a slot nobody reads.

The parent creates and unlinks the block (it outlives a crashed child); the child attaches.
Ordering relies on stores becoming visible in program order (x86-64 TSO). Each step below is a
separate numpy call, so the compiler cannot merge or reorder them.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import time
from dataclasses import dataclass
from multiprocessing import shared_memory

import numpy as np

MAGIC = 0x54454C4553494D31  # "TELESIM1"
SLOTS = 3
HEADER_BYTES = 256
# Header, as uint64: magic, width, height, slots, latest frame number (0: none yet).
_H_MAGIC, _H_WIDTH, _H_HEIGHT, _H_SLOTS, _H_LATEST = range(5)
_SLOT_META = 8  # per slot, uint64 after the header fields: seqlock, frame number, ticket
_STATS_AT = 128  # byte offset of the float64 stats the writer publishes


@dataclass(frozen=True)
class Frame:
    seq: int  # frame number, 1, 2, ... in drawing order
    ticket: int  # the newest command the child had applied when it drew this frame
    image: np.ndarray  # HxWx3 uint8 RGB, a private copy


class FrameRing:
    """Use FrameRing.create() in the owner and FrameRing.attach(name) in the writer."""

    def __init__(self, shm: shared_memory.SharedMemory, owner: bool):
        self.shm = shm
        self.owner = owner
        self.name = shm.name
        buf = shm.buf
        self._head = np.ndarray((5 + SLOTS * 3,), np.uint64, buf, 0)
        if self._head[_H_MAGIC] != MAGIC:
            raise ValueError(f"shared memory {shm.name} is not a frame ring")
        self.width = int(self._head[_H_WIDTH])
        self.height = int(self._head[_H_HEIGHT])
        self._meta = self._head[5:].reshape(SLOTS, 3)  # seqlock, frame number, ticket
        self._stats = np.ndarray((6,), np.float64, buf, _STATS_AT)
        size = self.height * self.width * 3
        self._pixels = [
            np.ndarray((self.height, self.width, 3), np.uint8, buf, HEADER_BYTES + i * size)
            for i in range(SLOTS)
        ]

    @classmethod
    def create(cls, width: int, height: int) -> FrameRing:
        if width <= 0 or height <= 0:
            raise ValueError(f"frame size must be positive, not {width}x{height}")
        name = f"telesim-{os.getpid()}-{secrets.token_hex(4)}"
        shm = shared_memory.SharedMemory(name, create=True, size=HEADER_BYTES + SLOTS * width * height * 3)
        head = np.ndarray((5,), np.uint64, shm.buf, 0)
        head[:] = (MAGIC, width, height, SLOTS, 0)
        del head  # a live view would stop shm.close() from releasing the buffer
        return cls(shm, owner=True)

    @classmethod
    def attach(cls, name: str) -> FrameRing:
        return cls(shared_memory.SharedMemory(name), owner=False)

    # --- writer ----------------------------------------------------------------------------
    def publish(self, rgba: np.ndarray, ticket: int = 0, seq: int | None = None) -> int:
        """Copy a HxWx3 or HxWx4 uint8 image into the next slot and make it the newest.

        `seq` lets a writer keep one numbering across rings (after a resize); it must grow.
        """
        seq = int(self._head[_H_LATEST]) + 1 if seq is None else seq
        k = seq % SLOTS
        self._meta[k, 0] += 1  # odd: readers keep off this slot
        self._pixels[k][...] = rgba[..., :3]
        self._meta[k, 1] = seq
        self._meta[k, 2] = ticket
        self._meta[k, 0] += 1  # even again: the slot is consistent
        self._head[_H_LATEST] = seq
        return seq

    def publish_stats(self, frames: int, mean_ms: float, p99_ms: float, fps: float, last_ms: float,
                      stamp: float) -> None:
        """`stamp` is time.monotonic() of the newest frame (one clock for every process)."""
        self._stats[:6] = (frames, mean_ms, p99_ms, fps, last_ms, stamp)

    # --- reader ----------------------------------------------------------------------------
    @property
    def latest_seq(self) -> int:
        return int(self._head[_H_LATEST])

    def read(self, newer_than: int = 0) -> Frame | None:
        """The newest consistent frame; None before the first one or if none is newer_than."""
        for _ in range(8):  # a retry only happens if the writer lapped the ring mid-copy
            seq = int(self._head[_H_LATEST])
            if seq <= newer_than:
                return None
            k = seq % SLOTS
            before = int(self._meta[k, 0])
            if before % 2:
                continue
            image = self._pixels[k].copy()
            number, ticket = int(self._meta[k, 1]), int(self._meta[k, 2])
            if int(self._meta[k, 0]) == before and number == seq:
                return Frame(seq, ticket, image)
        return None

    def stats(self) -> dict:
        frames, mean_ms, p99_ms, fps, last_ms, stamp = (float(x) for x in self._stats[:6])
        if frames and time.monotonic() - stamp > 1.0:
            fps = 0.0  # the writer has stopped (or, drawing only on change, has had nothing to draw)
        return {"frames": int(frames), "mean_ms": mean_ms, "p99_ms": p99_ms, "fps": fps, "last_ms": last_ms}

    # --- lifetime --------------------------------------------------------------------------
    def close(self) -> None:
        """Drop this process's mapping; the owner also removes the block (idempotent)."""
        if self.shm is None:
            return
        self._head = self._meta = self._stats = None
        self._pixels = []
        shm, self.shm = self.shm, None
        shm.close()
        if self.owner:
            with contextlib.suppress(FileNotFoundError):  # the resource tracker got there first
                shm.unlink()
