"""The replay's rough edges, smoothed (from an experimenter's try-out): ticks at nearly one time
stack in lanes instead of hiding each other, a legend names the tick colours, the plots read in
plain units (degrees, mm, ms) with no "(x0.001)" beside flat data, and a long path in the status
bar is cut in the middle with the whole of it in the tooltip."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.recording.recorder import SessionRecorder
from telesim_gui.core.recording.taps import PipelineTap
from telesim_gui.core.recording.timeline import Marker, ReplayTimeline
from telesim_gui.ui.replay.elided_label import ElidedLabel
from telesim_gui.ui.replay.markers import COLOURS, EventMarkers, lanes_of, legend_html
from telesim_gui.ui.replay.plots import ReplayPlots
from telesim_gui.ui.replay.timeline_bar import TimelineBar
from tests.recording.conftest import JOINTS, synthetic_cycle


def test_ticks_that_would_overlap_go_in_lanes_and_each_can_be_hovered(qtbot):
    # A pick and a tower 5 ms apart, a place a second later, on a 60 s strip 600 px wide.
    markers = [Marker(10.0, "pick", "pick"), Marker(10.005, "tower", "tower"), Marker(11.0, "place", "place")]
    strip = EventMarkers(markers, 0.0, 60.0)
    qtbot.addWidget(strip)
    strip.resize(600, strip.height())
    placed = strip.placed()
    lanes = {tick.marker.kind: lane for tick, _, lane in placed}
    assert lanes["pick"] != lanes["tower"], "the two at one time are stacked"
    assert lanes["place"] == 0, "a tick with room keeps the first lane"
    assert strip.lane_count() == 2
    x = next(x for tick, x, _ in placed if tick.marker.kind == "pick")
    lane_h = strip.height() / 2
    hovered = {strip.marker_at(x, (lane + 0.5) * lane_h).kind for lane in range(2)}
    assert hovered == {"pick", "tower"}, "each stacked tick is found in its own lane"


def test_lanes_are_reused_and_capped():
    assert lanes_of([0, 10, 20]) == [0, 0, 0]
    assert lanes_of([0, 1, 2, 30]) == [0, 1, 2, 0]
    assert lanes_of([0, 1, 2, 3, 4], max_lanes=3) == [0, 1, 2, 0, 1], "past the cap: the lane least recently used"


def test_the_legend_names_the_colours_of_the_kinds_recorded(qtbot):
    markers = [Marker(1.0, "pick", "pick"), Marker(2.0, "drop", "drop"), Marker(0.0, "phase_start", "phase_start")]
    text = legend_html(markers)
    for kind in ("pick", "drop"):
        assert COLOURS[kind] in text and kind in text
    assert "place" not in text, "only the kinds this recording has"
    assert "phase" in text and "corrected" in text
    assert legend_html([]) == ""


@pytest.fixture(scope="module")
def timeline(tmp_path_factory):
    path = tmp_path_factory.mktemp("edges") / "edges.mcap"
    with SessionRecorder(path, {"robot": "ur3_t42"}) as recorder:
        tap = PipelineTap(recorder, JOINTS)
        for k in range(1000):
            sample, target, cmd, times = synthetic_cycle(k)
            tap.cycle(cmd, sample, target, times)
    loaded = ReplayTimeline.load(path)
    yield loaded
    loaded.close()


def test_the_timeline_bar_shows_its_legend(timeline, qtbot):
    bar = TimelineBar(timeline)
    qtbot.addWidget(bar)
    assert bar.legend.objectName() == "tick-legend"
    assert bar.legend.text() == legend_html(timeline.markers)


def test_the_plots_read_in_degrees_and_never_rescale_themselves(timeline, qtbot):
    plots = ReplayPlots(timeline)
    qtbot.addWidget(plots)
    plots.follow(1.0)
    _, shown = plots.curve_data(f"joint:{JOINTS[0]}")
    t, q = timeline.window(1.0 - 20.0, 1.0 + 20.0, 600)["joints"]
    assert np.allclose(shown, np.degrees(q[:, 0])), "joints in degrees"
    assert "deg" in plots.plots["joints"].getAxis("left").labelText
    for plot in plots.plots.values():
        axis = plot.getAxis("left")
        axis.setRange(0.0, 0.0004)  # flat, tiny data: pyqtgraph's own scaling would say (x0.0001)
        assert "(x" not in axis.labelString(), axis.labelString()


def test_a_long_path_is_cut_in_the_middle_and_whole_in_the_tooltip(qtbot):
    path = "/home/experimenter/studies/pilot-2026/participant-P17/recordings/20261217-101500-ur3_t42-phase-task.mcap"
    label = ElidedLabel(path)
    qtbot.addWidget(label)
    label.show()
    label.resize(260, 20)
    qtbot.waitUntil(lambda: label.width() == 260)
    shown = label.text()
    assert shown != path and "…" in shown
    assert shown.startswith("/home") and shown.endswith(".mcap"), "its start and its file name stay"
    assert label.toolTip() == path and label.full_text == path
    wide = label.fontMetrics().horizontalAdvance(path) + 20
    label.resize(wide, 20)
    qtbot.waitUntil(lambda: label.width() == wide)
    assert label.text() == path, "room enough: whole"
