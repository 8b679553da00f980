"""`autopilot --record`: samples, commands, target, detected events and cubes, at a modest rate."""

from __future__ import annotations

from collections import Counter

from telesim_gui import cli
from telesim_gui.core.recording.channels import COMMAND, CUBES, SAMPLE, STUDY_EVENT, TARGET
from telesim_gui.core.recording.reader import Recording


def test_autopilot_records_the_session(tmp_path, capsys):
    out = tmp_path / "autopilot.mcap"
    code = cli.main(["autopilot", "--robot", "ur3_t42", "--out", str(tmp_path / "study"), "--minutes", "0.25",
                     "--record", str(out)])
    stdout = capsys.readouterr().out
    assert code in (0, 1)  # 1: the detector and the script disagree, which is not this test's business
    assert "(0 dropped)" in stdout
    read = list(Recording(out))
    topics = Counter(r.topic for r in read)
    assert 13 * 80 < topics[SAMPLE] < 15 * 90  # every sample of the 90 Hz operator over 15 s
    assert 15 * 45 < topics[COMMAND] <= 15 * 50 + 1  # thinned to 50 Hz
    assert topics[TARGET] > 0 and 15 * 9 <= topics[CUBES] <= 15 * 10 + 1
    cubes = next(r.value for r in read if r.topic == CUBES)
    assert cubes.poses and all(name.startswith("cube:") for name in cubes.poses)
    events = [r.value for r in read if r.topic == STUDY_EVENT]
    assert all(e.source == "auto" and e.participant_id == "AUTOPILOT" for e in events)
