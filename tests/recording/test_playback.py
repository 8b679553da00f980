"""The replay clock on a fake clock: play, pause, seek, speed, and stopping at the end."""

from __future__ import annotations

import pytest

from telesim_gui.core.recording.playback import Playback
from telesim_gui.testing.clock import FakeClock


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def playback(clock):
    return Playback(2.0, 12.0, clock=clock)


def test_it_starts_paused_at_the_start_and_play_advances_with_the_clock(playback, clock):
    assert playback.now() == 2.0 and not playback.playing
    clock.now += 5
    assert playback.now() == 2.0  # paused: time passes, the playhead does not
    playback.play()
    clock.now += 1.5
    assert playback.now() == pytest.approx(3.5)


def test_pause_holds_the_playhead_and_play_resumes_from_it(playback, clock):
    playback.play()
    clock.now += 2
    playback.pause()
    clock.now += 10
    assert playback.now() == pytest.approx(4.0)
    assert playback.toggle() is True
    clock.now += 1
    assert playback.now() == pytest.approx(5.0)


def test_seek_moves_the_playhead_clamped_and_playing_goes_on_from_there(playback, clock):
    playback.play()
    clock.now += 1
    assert playback.seek(8.0) == 8.0
    clock.now += 0.5
    assert playback.now() == pytest.approx(8.5)
    assert playback.seek(-3) == 2.0 and playback.seek(99) == 12.0
    assert playback.skip(-5) == pytest.approx(7.0)


def test_speed_scales_what_follows_not_what_was(playback, clock):
    playback.play()
    clock.now += 2  # at 1x: 4.0
    playback.set_speed(4.0)
    clock.now += 1
    assert playback.now() == pytest.approx(8.0)
    playback.set_speed(0.25)
    clock.now += 2
    assert playback.now() == pytest.approx(8.5)
    for bad in (0.1, 8.0):
        with pytest.raises(ValueError, match="speed"):
            playback.set_speed(bad)
    assert playback.speed == 0.25


def test_the_end_pauses_there_and_play_starts_over(playback, clock):
    playback.play()
    clock.now += 60
    assert playback.now() == 12.0 and not playback.playing
    playback.play()
    assert playback.now() == 2.0 and playback.playing
