"""The questionnaire dialog is generated from questionnaire data: scale rows with their anchors,
number, choice and text items; required items are enforced with one message, and the values
given are what is submitted."""

from __future__ import annotations

import pytest

from telesim_gui.core.study.questionnaires import Questionnaire, builtin
from telesim_gui.ui.study.questionnaire_dialog import QuestionnaireDialog

from .conftest import activate, begin, write_protocol

MIXED = Questionnaire.model_validate({"name": "mixed", "title": "Mixed", "items": [
    {"id": "ease", "prompt": "How easy?", "kind": "scale", "min": -2, "max": 2,
     "anchors": {-2: "Hard", 0: "Neutral", 2: "Easy"}},
    {"id": "hours", "prompt": "Hours of VR per week", "kind": "number", "min": 0, "max": 80},
    {"id": "hand", "prompt": "Dominant hand", "kind": "choice", "options": ["left", "right"]},
    {"id": "comment", "prompt": "Anything else?", "kind": "text", "required": False},
]})


@pytest.fixture
def submitted():
    return []


def dialog_for(qtbot, questionnaires, submitted, refuse=None):
    def on_submit(answers):
        submitted.append(dict(answers))
        return refuse

    return activate(qtbot, QuestionnaireDialog(questionnaires, "After A", on_submit))


def test_scales_show_their_anchors_and_nothing_is_preselected(qtbot, submitted):
    d = dialog_for(qtbot, [MIXED], submitted)
    ease = d.form.fields["ease"]
    assert sorted(ease.buttons) == [-2, -1, 0, 1, 2]
    assert ease.labels[0].text() == "0\nNeutral"  # an inner anchor sits under its value
    assert (ease.low.text(), ease.labels[-2].text(), ease.high.text()) == ("Hard", "-2", "Easy")
    assert d.form.values() == {}


def test_required_items_are_enforced_with_one_message(qtbot, submitted):
    d = dialog_for(qtbot, [MIXED], submitted)
    d.form.fields["ease"].buttons[-1].click()
    d.submit_button.click()
    assert submitted == [] and d.isVisible()
    assert d.error.text() == "Please answer every question marked * (2 are left: “Hours of VR per week”, “Dominant hand”)."
    d.form.fields["hours"].setValue(0)  # zero is an answer, the dash below it is not
    d.form.fields["hand"].setCurrentIndex(2)
    d.submit_button.click()
    assert submitted == [{"ease": -1, "hours": 0, "hand": "right"}]
    assert not d.isVisible()


def test_a_refused_submission_keeps_the_dialog_with_the_reason(qtbot, submitted):
    d = dialog_for(qtbot, [builtin("seq")], submitted, refuse="seq: must be a whole number from 1 to 7")
    d.form.fields["seq"].buttons[7].click()
    d.submit_button.click()
    assert submitted == [{"seq": 7}]
    assert d.isVisible() and "from 1 to 7" in d.error.text()


def test_the_protocols_sus_and_seq_are_recorded(qtbot, panel, mode, clock, tmp_path):
    with_sus = write_protocol(tmp_path / "with_sus.yaml", training_s=0,
                              questionnaires={"after_condition": ["seq", "sus"]})
    mode.open(str(with_sus), mode.chosen_folder)
    session = begin(mode)
    panel.start()
    clock.advance(121)
    panel.tick()
    qtbot.waitUntil(lambda: panel.questionnaire_dialog is not None)
    d = panel.questionnaire_dialog
    assert [q.name for q in d.form.questionnaires] == ["seq", "sus"]
    d.form.fields["seq"].buttons[3].click()
    for k in range(1, 11):
        d.form.fields[f"sus_{k}"].buttons[4 if k % 2 else 2].click()
    d.submit_button.click()
    assert not d.isVisible() and session.condition.name == "B"
    answers = {a.item: a.value for a in mode.journal.answers("P01") if a.condition == "A"}
    assert answers["seq"] == "3" and answers["sus_1"] == "4" and answers["sus_10"] == "2" and len(answers) == 11
