"""The one FakeClock the suite's study, recording and playback tests share."""

from __future__ import annotations

import pytest

from telesim_gui.testing.clock import FakeClock


def test_it_reads_what_the_test_set_and_only_goes_forward():
    clock = FakeClock()
    assert clock() == 1000.0  # away from 0, as time.monotonic() is
    clock.advance(2.5)
    clock.now += 0.5  # the playback tests move it directly
    assert clock() == 1003.0
    with pytest.raises(ValueError, match="does not go back"):
        clock.advance(-1.0)
    assert FakeClock(start=5.0)() == 5.0
