"""The replay window, offscreen, on a recording of a short real run: seeking drives the twin to
the recorded joints, the study events are ticks that seek, Space plays, a bad file is one line."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.devices.sources import open_source
from telesim_gui.core.motion.pipeline import MotionPipeline
from telesim_gui.core.motion.runner import PipelineRunner
from telesim_gui.core.recording.channels import COMMAND
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import record_study_event, runner_sink
from telesim_gui.core.study.records import StudyEvent
from telesim_gui.ui.replay.app import ReplayUnavailable, open_replay, run_replay

EVENT_CYCLES = {250: "pick", 600: "place"}  # 0.5 s and 1.2 s into the run


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """What `run --record` writes (the same runner_sink and metadata), plus two study events."""
    path = tmp_path_factory.mktemp("replay") / "run.mcap"
    loaded = load_profile("ur3_t42", deep=False)
    pipeline = MotionPipeline(loaded)
    source = open_source("script:figure8", loaded.profile, pipeline.kin.tcp_pose(pipeline.kin.home))
    recorder = SessionRecorder(path, {"robot": loaded.label, "source": "script:figure8"})
    runner = PipelineRunner(pipeline, source)
    runner.sinks.append(runner_sink(recorder, pipeline, lambda: runner.source.latest()))
    cycles = [0]

    def study(cmd):
        cycles[0] += 1
        if (kind := EVENT_CYCLES.get(cycles[0])) is not None:
            event = StudyEvent(cycles[0], "S1", "P01", "c", "ur3_t42", "script", "task", kind, cmd.t,
                               "2026-01-01T10:00:00+01:00", "auto", "red")
            record_study_event(recorder, cmd.t, event)

    runner.sinks.append(study)
    source.connect()
    runner.run_for(2.0)
    source.close()
    recorder.close()
    pipeline.close()
    assert runner.error is None and recorder.error is None
    commands = [r.value for r in Recording(path, {COMMAND})]
    return path, commands


@pytest.fixture(scope="module")
def window(recording, qapp):
    win = open_replay(recording[0])
    win.show()
    yield win
    win.close()


def _recorded_at(commands, t):
    """The last command released at or before t, found without the timeline."""
    return [c for c in commands if c.t <= t][-1]


def test_seek_drives_the_twin_to_the_recorded_joints(window, recording, qtbot):
    _, commands = recording
    sent = []
    window.session.state_changed.connect(sent.append)  # what the renderer is handed too
    names = window.loaded.profile.arm.joint_names
    for t in (0.3, 1.234, 1.9):
        window.seek(t)
        expected = _recorded_at(commands, t)
        assert [sent[-1].joints[n] for n in names] == pytest.approx(expected.q.tolist(), abs=1e-9)
        assert np.array_equal(window.last_state.q, expected.q)
        tcp = window.renderer.markers.tcp_pose  # the TCP marker moved with the arm
        assert np.allclose(tcp[0], window.session.tcp_pose()[0]) and np.allclose(tcp[1], window.session.tcp_pose()[1])
    # The plots follow: the cursor at now, the joints around it, the TCP error where engaged.
    assert window.plots.cursors["joints"].value() == pytest.approx(1.9 - window.timeline.start)
    x, q0 = window.plots.curve_data(f"joint:{names[0]}")
    assert len(x) > 100 and x[0] <= 1.9 - window.timeline.start <= x[-1]
    _, error = window.plots.curve_data("tcp_error_mm")
    assert np.isfinite(error).any() and np.nanmax(error) < 50  # mm: figure8 is tracked closely
    # ...and the renderer draws it.
    # (The renderer runs niced: on a loaded machine its first frame can take most of a minute.)
    qtbot.waitUntil(lambda: window.renderer.renderer is not None and window.twin_view.painted_frames > 0, timeout=90_000)
    assert window.renderer.error is None


def test_the_study_events_are_ticks_that_play_from_before_them(window, recording, qtbot):
    """A tick plays its event from 2 s before it (here clamped to the start: the run is 2 s);
    tests/ui/test_replay_cameras.py checks the 2 s on a longer recording with a clock of its own."""
    markers = window.bar.markers
    assert len(markers.markers) == len(EVENT_CYCLES)
    assert [m.kind for m in markers.markers] == list(EVENT_CYCLES.values())
    place = markers.markers[1]
    window.seek(window.timeline.end)
    qtbot.mouseClick(markers, Qt.MouseButton.LeftButton, pos=QPoint(round(markers.x_of(place.t)), 8))
    assert window.playback.playing and window.playback.now() >= window.timeline.start
    window.pause()
    window.seek(place.t)
    assert window.last_state.last_event is not None and "place" in window.event_label.text()


def test_the_status_bar_names_the_file_whole_in_its_tooltip(window):
    label = window.path_label
    assert label.full_text == str(window.timeline.path) == label.toolTip()
    assert label.text() in (label.full_text, label.fontMetrics().elidedText(
        label.full_text, Qt.TextElideMode.ElideMiddle, label.width())), "cut in the middle if at all"


def test_space_plays_and_the_playhead_moves_the_slider(window, qtbot):
    window.seek(window.timeline.start)
    window.set_speed(4.0)
    before = window.bar.slider.value()
    window.activateWindow()
    qtbot.keyClick(window, Qt.Key.Key_Space)
    assert window.playback.playing
    qtbot.waitUntil(lambda: window.last_state.t > window.timeline.start + 0.5, timeout=5_000)
    assert window.bar.slider.value() > before
    qtbot.keyClick(window, Qt.Key.Key_Space)
    assert not window.playback.playing
    paused_at = window.playback.now()
    qtbot.keyClick(window, Qt.Key.Key_Left)  # 5 s back: clamped to the start
    assert window.playback.now() == window.timeline.start < paused_at


def test_a_bad_file_is_one_line_and_exit_2(tmp_path, capsys, qapp):
    text = tmp_path / "notes.txt"
    text.write_text("not a recording")
    assert run_replay(text) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and str(text) in lines[0] and "not an MCAP recording" in lines[0]
    empty = tmp_path / "empty.mcap"
    SessionRecorder(empty, {"robot": "ur3_t42"}).close()
    with pytest.raises(ReplayUnavailable, match="no commands"):
        open_replay(empty, renderer=None)


def test_a_click_on_the_timeline_jumps_to_the_clicked_time(window, qtbot):
    """Within a pixel's worth, on the scale the event ticks are drawn on (not a page step)."""
    slider, markers = window.bar.slider, window.bar.markers
    start, duration = window.timeline.start, window.timeline.duration
    usable = markers.width() - 2 * markers.margin
    pixel_s = duration / usable
    y = slider.height() // 2
    for fraction in (0.8, 0.25, 0.6):
        window.seek(start if fraction > 0.5 else window.timeline.end)  # the handle far from the click
        x = round(markers.margin + fraction * usable)
        clicked_t = start + (x - markers.margin) / usable * duration
        qtbot.mouseClick(slider, Qt.MouseButton.LeftButton, pos=QPoint(x, y))
        assert window.playback.now() == pytest.approx(clicked_t, abs=pixel_s), fraction
        assert abs(markers.x_of(window.playback.now()) - x) <= 1.0
    # Between the ticks, the strip above jumps the same way (a tick would seek to its event).
    x = round(markers.margin + 0.1 * usable)
    assert markers.marker_at(x) is None
    qtbot.mouseClick(markers, Qt.MouseButton.LeftButton, pos=QPoint(x, 8))
    assert window.playback.now() == pytest.approx(start + (x - markers.margin) / usable * duration, abs=pixel_s)


def test_a_wide_window_draws_the_twin_at_the_views_aspect(window, qtbot):
    # Before, the replay kept its 4:3 picture and stretched it over the view: cut and blocky.
    window.resize(1600, 700)
    qtbot.waitUntil(lambda: tuple(window.renderer.size) == window.twin_view.wanted_render_size(), timeout=10_000)
    width, height = window.renderer.size
    assert abs(width / height - window.twin_view.width() / window.twin_view.height()) < 0.05


def test_on_a_laptops_screen_the_window_fits_and_ctrl_w_closes_it(recording, qapp, qtbot, monkeypatch):
    """It used to open at 1280x800 whatever the screen: on a 1366x768 laptop the slider and the
    status line were below the screen's edge."""
    from PySide6.QtCore import QRect

    from telesim_gui.ui import window_geometry

    laptop = QRect(0, 0, 1366, 740)  # 768 less a panel
    monkeypatch.setattr(window_geometry, "available_geometry", lambda _window: laptop)
    win = open_replay(recording[0], renderer=None)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    assert win.frameGeometry().height() <= laptop.height() and laptop.contains(win.geometry())
    from PySide6.QtGui import QKeySequence

    (close,) = [a for a in win.actions() if a.shortcut() == QKeySequence("Ctrl+W")]
    close.trigger()
    qtbot.waitUntil(lambda: not win.isVisible(), timeout=5_000)
