"""bench-gui measures a real run: frames get painted, the pipeline runs, and the app's renderer
and TinyRenderer are each timed with no frame cap."""

from __future__ import annotations

import json

from telesim_gui.cli import main


def test_bench_gui_reports_measured_figures(qapp, capsys):
    code = main(["bench-gui", "--robot", "ur3_t42", "--seconds", "3", "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    r = json.loads(out)
    assert r["painted_fps"] > 0 and r["rendered_fps"] > 0
    assert r["pipeline"]["rate_hz"] > 100  # it ran beside the GUI (the target is bench's to judge)
    assert r["tiny"]["fps"] > 0 and r["uncapped"]["fps"] > 0
    assert r["speedup_vs_tiny"] == r["uncapped"]["fps"] / r["tiny"]["fps"]
    assert "tiny" in r["tiny"]["renderer"].lower()
    assert r["pipeline"]["scheduling"]  # how the loop was scheduled is part of the figures
    assert 50 < r["rss_mb"]["peak"] < 4000
    assert r["stall_ms"]["max"] >= r["stall_ms"]["p99"] >= 0
    for start in ("cold", "warm"):  # time to a ready pipeline and to a picture, caches empty and filled
        s = r["startup_s"][start]
        assert 0 < s["pipeline_ready"] < 120 and 0 < s["first_frame"] < 120


def test_bench_gui_rejects_a_bad_script(capsys):
    assert main(["bench-gui", "--script", "nope"]) == 2  # bad input, as every command says it
    assert "unknown script 'nope'" in capsys.readouterr().err
