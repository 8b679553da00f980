"""The contract of a pose source (core/devices/pose_source.py), as the 500 Hz pipeline and the
window rely on it: latest() never blocks nor raises and gives None or a well-formed sample;
wait_for_sample() returns by its timeout; status() tells the state; and once a source is closed
there is no newest sample, so the pipeline never steers from a dead connection."""

from __future__ import annotations

import time
from typing import ClassVar

from telesim_gui.core.devices.pose_source import PoseSource, SourceStatus
from telesim_gui.testing.conformance.base import CONNECTED, DISCONNECTED, DriverConformance
from telesim_gui.testing.conformance.samples import sample_problems
from telesim_gui.testing.conformance.waiting import returns_within, wait_until


class PoseSourceConformance(DriverConformance):
    KIND = "source"
    BASE = PoseSource
    FRAME: ClassVar[str] = "robot"  # the frame its samples are in ("steamvr" for a VR tracker)
    SAMPLES_WANTED: ClassVar[int] = 3  # distinct samples looked at once connected

    def feed(self, source: PoseSource) -> None:
        """Make the device send something (a datagram to a UDP source, a message on the
        rosbridge stand-in); called while waiting for samples. Default: it moves on its own."""

    def poke(self, driver) -> None:
        self.feed(driver)

    # --- helpers ---

    def connected(self) -> tuple[PoseSource, float]:
        source = self.open()
        since = time.monotonic()
        self.connect(source)
        return source, since

    def first_sample(self, source: PoseSource):
        sample = wait_until(source.latest, self.WAIT_S, poke=lambda: self.feed(source))
        assert sample is not None, f"no sample within {self.WAIT_S:.0f} s of connect(): {source.status()}"
        return sample

    # --- the checks ---

    def test_latest_is_none_until_connected(self):
        source = self.open()
        assert source.latest() is None
        assert isinstance(source.status(), SourceStatus) and source.status().state == DISCONNECTED

    def test_its_samples_are_well_formed(self):
        source, since = self.connected()
        seen = [self.first_sample(source)]
        deadline = time.monotonic() + self.WAIT_S
        while len(seen) < self.SAMPLES_WANTED and time.monotonic() < deadline:
            self.feed(source)
            sample = source.latest()
            if sample is not None and sample is not seen[-1]:
                seen.append(sample)
            time.sleep(0.005)
        now = time.monotonic()
        for sample in seen:
            problems = sample_problems(sample, self.FRAME, since, now)
            assert not problems, f"{type(source).__name__}: " + "; ".join(problems)

    def test_status_counts_what_it_received(self):
        source, _ = self.connected()
        self.first_sample(source)
        status = source.status()
        assert isinstance(status, SourceStatus) and status.state == CONNECTED, status
        assert status.received >= 1, f"a sample came but status().received is {status.received}"
        assert status.rate_hz >= 0 and all(isinstance(k, str) and n > 0 for k, n in status.dropped.items())

    def test_after_close_there_is_no_newest_sample(self):
        source, _ = self.connected()
        self.first_sample(source)
        returns_within(source.close, self.WAIT_S, "close()")
        assert source.latest() is None, "a closed source still hands out its last sample"
        assert source.status().state == DISCONNECTED

    def test_wait_for_sample_returns_by_its_timeout(self):
        source, _ = self.connected()
        newest = self.first_sample(source)
        # A bool either way, and back by the timeout: the pipeline's loop waits here each cycle.
        came = returns_within(lambda: source.wait_for_sample(newest, 0.05), self.WAIT_S, "wait_for_sample()")
        assert isinstance(came, bool)
        assert returns_within(lambda: source.wait_for_sample(None, self.WAIT_S), 2 * self.WAIT_S,
                              "wait_for_sample(None, …)") is True, "a sample is there: not None"
