"""The parent's side of one view's frames: its ring, and the previous ring across a resize.

After a resize the child draws into a new ring; until the new one has its first frame the old
one still holds the newest picture, so a reader keeps getting frames (at the old size) instead
of a gap. The caller serialises access (RendererProcess holds one lock for all its views).
"""

from __future__ import annotations

from telesim_gui.render.frames import Frame, FrameRing


class ViewRings:
    def __init__(self, width: int, height: int):
        self.ring: FrameRing | None = FrameRing.create(width, height)
        self.old_ring: FrameRing | None = None

    @property
    def size(self) -> tuple[int, int]:
        return (self.ring.width, self.ring.height) if self.ring is not None else (0, 0)

    @property
    def names(self) -> list[str]:
        return [r.name for r in (self.ring, self.old_ring) if r is not None]

    def replace(self, width: int, height: int) -> FrameRing:
        """A new ring to draw into; keeps the newest ring that has been drawn as the fallback."""
        ring = FrameRing.create(width, height)
        if self.old_ring is None:
            self.old_ring = self.ring
        elif self.ring.latest_seq:
            self.old_ring.close()
            self.old_ring = self.ring
        else:
            self.ring.close()  # an in-between size that was never drawn
        self.ring = ring
        return ring

    def read(self, newer_than: int = 0) -> Frame | None:
        ring = self.ring
        if ring is None or ring.shm is None:
            return None
        frame = ring.read(newer_than)
        if frame is None and self.old_ring is not None and not ring.latest_seq:
            return self.old_ring.read(newer_than)
        if frame is not None and self.old_ring is not None:
            self.old_ring.close()
            self.old_ring = None
        return frame

    def stats(self) -> dict | None:
        rings = [r for r in (self.ring, self.old_ring) if r is not None and r.shm is not None]
        return next((r.stats() for r in rings if r.latest_seq), None)

    def close(self) -> None:
        for ring in (self.ring, self.old_ring):
            if ring is not None:
                ring.close()
