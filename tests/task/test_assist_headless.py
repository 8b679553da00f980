"""The headless autopilot with the twin's help (issue 17, items 2 and 5): the same pipeline with
an Assistant between the scripted operator and it, the operator holding the assist input by its
rule, the starts and ends handed over as they come; and the autopilot command's study files."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from telesim_gui.cli import main
from telesim_gui.core.bench.audit import CommandAudit
from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.recording.channels import ASSIST_STATE
from telesim_gui.core.recording.reader import Recording
from telesim_gui.core.task.assist.hand_space import Rebind
from telesim_gui.core.task.assist.modes import parse_assistance
from telesim_gui.core.task.autopilot_assist import HandOffset
from telesim_gui.core.task.headless import compare, run_headless
from tests.task.assist_rig import tcp_cap_m

SECONDS = 13.0  # the first cube's assisted grasp and place, with the ideal scripted hand


@pytest.fixture(scope="module")
def assisted():
    loaded = load_profile("ur3_t42", deep=False)
    cycles, handed = [], []

    def on_step(cmd, sample, pipeline, task):
        target = pipeline.target
        cycles.append((cmd, None if target is None else target[0].copy()))

    run = run_headless(loaded, SECONDS, assistance=parse_assistance("assisted_grasp"), on_step=on_step,
                       on_assist=lambda e: handed.append((len(cycles), e)))
    return loaded, run, cycles, handed


def test_the_twin_grasps_and_places_for_the_scripted_operator_who_goes_on_from_its_hand_back(assisted):
    _, run, _, handed = assisted
    kinds = [(e.kind, e.goal, e.note) for _, e in handed]
    assert kinds[:4] == [("assist_start", run.assists[0].goal, ""),
                         ("assist_end", run.assists[0].goal, "lifted: handed back"),
                         ("assist_start", "tower", ""), ("assist_end", "tower", "set down: handed back")]
    assert [e for _, e in handed] == run.assists  # handed over as they came, each once
    assert run.assisted >= 2 and run.unassisted == 0
    # The operator waited for the twin and went on from where it left the hand: its moves
    # arrived (none given up), and what it meant to do is what the twin's detector saw.
    assert run.gave_up == 0
    assert compare(run) == []
    picks = [e for e in run.detected if e.kind == "pick"]
    places = [e for e in run.detected if e.kind == "place"]
    assert picks and places and places[0].cube == picks[0].cube == run.assists[0].goal


def test_the_hand_back_moves_the_target_no_more_than_one_cycle_can_and_every_command_passes_the_audit(assisted):
    loaded, run, cycles, handed = assisted
    audit = CommandAudit(loaded, 500.0)
    try:
        ends = [k for k, e in handed if e.kind == "assist_end"]
        assert ends
        for k in ends:  # the cycle the end was handed over in, and the one after
            for i in (k - 1, k):
                jump = float(np.linalg.norm(cycles[i + 1][1] - cycles[i][1]))
                assert jump <= tcp_cap_m(audit, cycles[i][0].q), f"the target moved {jump * 1000:.2f} mm"
        report = audit.audit([cmd for cmd, _ in cycles])
        assert report.commands == len(cycles) and report.violations == 0, report.examples
    finally:
        audit.close()


def test_the_operators_hand_offset_undoes_the_rebind_so_the_pose_it_means_is_the_one_emitted():
    rebind = Rebind()
    turn = np.array([0.0, 0.0, np.sin(0.2), np.cos(0.2)])
    rebind.to((np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.0, 0.0, 1.0])), (np.array([0.12, 0.18, 0.35]), turn))
    offset = HandOffset()
    meant = (np.array([0.4, -0.1, 0.2]), np.array([0.0, np.sin(0.3), 0.0, np.cos(0.3)]))
    assert offset.identity and np.allclose(offset.apply(meant)[0], meant[0])
    offset.invert(rebind.position, rebind.orientation)
    emitted = rebind.apply(offset.apply(meant))
    assert np.allclose(emitted[0], meant[0]) and abs(abs(np.dot(emitted[1], meant[1])) - 1.0) < 1e-12
    back = offset.meant(offset.apply(meant))
    assert np.allclose(back[0], meant[0]) and abs(abs(np.dot(back[1], meant[1])) - 1.0) < 1e-12


def read_rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def test_an_assisted_autopilot_session_exports_and_analyses_like_a_direct_one(tmp_path, capsys):
    out, recording = tmp_path / "study", tmp_path / "run.mcap"
    code = main(["autopilot", "--robot", "ur3_t42", "--out", str(out), "--minutes", str(8 / 60),
                 "--assistance", "assisted_grasp", "--record", str(recording)])
    said = capsys.readouterr()
    assert code == 0, said.err
    assert re.search(r"assisted_grasp: [1-9]\d* assist\(s\)", said.out), said.out
    [row] = read_rows(out / "sessions.csv")
    assert row["condition"] == "ur3_t42, assisted_grasp" and row["assistance"] == "assisted_grasp"
    assert 1.0 < float(row["assisted_s"]) < 8.0 and float(row["assisted_share"]) == pytest.approx(
        float(row["assisted_s"]) / float(row["duration_s"]), abs=1e-6)
    marks = [r for r in read_rows(out / "events.csv") if r["event"] in ("assist_start", "assist_end")]
    assert [r["event"] for r in marks[:2]] == ["assist_start", "assist_end"] and {r["source"] for r in marks} == {"auto"}
    assert marks[1]["note"] == "lifted: handed back" and marks[0]["cube"] == marks[1]["cube"] != ""
    assert main(["analyze", str(out), "--out", str(tmp_path / "analysis"), "--source", "auto"]) == 0
    assert (tmp_path / "analysis" / "towers_by_mode.png").exists()
    [person] = read_rows(tmp_path / "analysis" / "participants.csv")
    assert person["assistance"] == "assisted_grasp" and person["picks"] == "1"
    # The recording has the twin's help as the live session's does (/assist/state).
    states = [r.value for r in Recording(recording) if r.topic == ASSIST_STATE]
    assert {s.mode for s in states} == {"assisted_grasp"}
    first = next(i for i, s in enumerate(states) if s.active)
    # The script's hand comes down onto the cube from straight above it, turned to it: the twin
    # descends at once, no line-up move first (approach.py, straight_in).
    assert states[first].phase == "descending"
    assert any(not s.active and s.note == "lifted: handed back" for s in states[first:])  # and the hand-back


def test_a_bad_assistance_is_one_line_naming_it(tmp_path, capsys):
    code = main(["autopilot", "--robot", "ur3_t42", "--out", str(tmp_path), "--assistance", "blend?gain=x"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("autopilot: --assistance: assistance 'blend?gain=x': gain")
