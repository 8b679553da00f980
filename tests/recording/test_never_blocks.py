"""The recorder never holds up its caller: a stalled disk costs counted drops, not a stalled
pipeline; a normal one at 500 Hz drops nothing."""

from __future__ import annotations

import io
import time

from telesim_gui.core.recording.channels import COMMAND, SAMPLE
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import PipelineTap

from .conftest import JOINTS, synthetic_cycle


class StalledDisk(io.BytesIO):
    """Every write takes a quarter of a second, as a failing USB stick might."""

    def write(self, data) -> int:
        time.sleep(0.25)
        return super().write(data)


def _paced(tap: PipelineTap, seconds: float, rate_hz: float = 500.0) -> list[float]:
    """Feed the tap at rate_hz in real time; how long each cycle's recording took the caller."""
    took, start = [], time.perf_counter()
    for k in range(int(seconds * rate_hz)):
        due = start + k / rate_hz
        while time.perf_counter() < due:
            time.sleep(max(due - time.perf_counter() - 2e-4, 0))
        sample, target, cmd, times = synthetic_cycle(k, rate_hz)
        began = time.perf_counter()
        tap.cycle(cmd, sample, target, times)
        took.append(time.perf_counter() - began)
    return took


def test_a_stalled_writer_costs_counted_drops_not_a_stalled_caller():
    recorder = SessionRecorder(StalledDisk(), queue_size=200)
    took = _paced(PipelineTap(recorder, JOINTS), 1.5)
    recorder.close()
    total = recorder.totals()
    assert total.dropped > 0 and total.received == total.written + total.dropped
    assert sorted(took)[int(len(took) * 0.99)] < 0.005 and max(took) < 0.05  # never a 0.25 s write


def test_500_hz_for_a_few_seconds_drops_nothing(tmp_path):
    path = tmp_path / "rate.mcap"
    recorder = SessionRecorder(path)
    took = _paced(PipelineTap(recorder, JOINTS), 4.0)
    recorder.close()
    counts = recorder.counts()
    assert counts[COMMAND].received == 2000 and counts[SAMPLE].received == 2000
    assert recorder.totals().dropped == 0 and recorder.totals().written == recorder.totals().received
    assert sum(1 for r in Recording(path, {COMMAND})) == 2000
    assert sorted(took)[len(took) // 2] < 5e-4  # a queue put per channel, not disk I/O
