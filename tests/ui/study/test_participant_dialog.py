"""The participant dialog: a pseudonymous ID (a name is refused), consent required, the
pre-questionnaire from the protocol, the condition order shown for the participant number."""

from __future__ import annotations

import pytest

from telesim_gui.ui.study.participant_dialog import pseudonym_problem


@pytest.fixture
def dialog(qtbot, panel):
    d = panel.setup.new_participant()
    assert d is not None and d.isVisible()
    return d


def fill_pre(dialog, age=31):
    fields = dialog.form.fields
    fields["age"].setValue(age)
    fields["gender"].setCurrentIndex(fields["gender"].findData("female"))
    fields["vr_experience"].buttons[2].click()
    fields["robot_experience"].buttons[5].click()


@pytest.mark.parametrize("pid", ["Alice", "John Smith", "anna.k", "Maria3x"])
def test_name_like_ids_are_refused(pid):
    assert "looks like a name" in pseudonym_problem(pid)


@pytest.mark.parametrize("pid", ["P07", "S-012", "TS_3", "42"])
def test_codes_are_accepted(pid):
    assert pseudonym_problem(pid) is None


def test_no_session_starts_without_consent_or_with_a_name(qtbot, dialog, mode):
    dialog.id_edit.setText("Alice")
    fill_pre(dialog)
    dialog.consent_box.setChecked(True)
    dialog.begin_button.click()
    assert dialog.isVisible() and "looks like a name" in dialog.error.text()
    dialog.id_edit.setText("P07")
    dialog.consent_box.setChecked(False)
    dialog.begin_button.click()
    assert dialog.isVisible() and "consent" in dialog.error.text()
    assert mode.session is None and mode.journal.participants() == []


def test_the_pre_questionnaire_is_required_then_stored(qtbot, dialog, mode):
    dialog.id_edit.setText("P07")
    dialog.consent_box.setChecked(True)
    dialog.begin_button.click()
    assert "4 are left" in dialog.error.text() and mode.session is None
    fill_pre(dialog)
    dialog.begin_button.click()
    assert not dialog.isVisible()
    assert mode.session.participant.participant_id == "P07"
    assert mode.journal.participant("P07").answers == {
        "age": "31", "gender": "female", "vr_experience": "2", "robot_experience": "5"}


def test_the_number_shows_the_condition_order_and_a_taken_number_is_refused(qtbot, panel, dialog, mode):
    assert dialog.number_box.value() == 1
    assert dialog.order_label.text().startswith("A → B")
    dialog.number_box.setValue(2)
    assert dialog.order_label.text().startswith("B → A")
    dialog.id_edit.setText("P02")
    dialog.consent_box.setChecked(True)
    fill_pre(dialog)
    dialog.begin_button.click()
    assert [c.name for c in mode.session.conditions] == ["B", "A"]
    panel.setup.end_session_now()
    second = panel.setup.new_participant()
    assert second.number_box.value() == 3  # the next free number is offered
    second.number_box.setValue(2)
    second.id_edit.setText("P03")
    second.consent_box.setChecked(True)
    fill_pre(second)
    second.begin_button.click()
    assert second.isVisible() and "already taken by 'P02'" in second.error.text()


def test_the_id_field_has_the_focus_when_the_dialog_opens(qtbot, dialog):
    dialog.activateWindow()
    qtbot.waitUntil(lambda: dialog.isActiveWindow(), timeout=5000)
    assert dialog.focusWidget() is dialog.id_edit


def test_an_error_goes_once_what_it_is_about_is_fixed(qtbot, dialog):
    dialog.begin_button.click()
    assert dialog.error.isVisible() and dialog.error.text().startswith("Enter a participant ID")
    qtbot.keyClicks(dialog.id_edit, "P07")
    assert not dialog.error.isVisible()  # no stale "Enter a participant ID" beside P07

    dialog.begin_button.click()
    assert dialog.error.isVisible() and "consent" in dialog.error.text()
    dialog.id_edit.setText("P08")  # an edit elsewhere does not hide it: the consent is still missing
    assert dialog.error.isVisible()
    dialog.consent_box.setChecked(True)
    assert not dialog.error.isVisible()

    dialog.begin_button.click()
    assert "4 are left" in dialog.error.text()
    dialog.form.fields["age"].setValue(31)
    assert dialog.error.isVisible() and "3 are left" in dialog.error.text()  # the count follows
    fill_pre(dialog)
    assert not dialog.error.isVisible()


def test_a_taken_number_error_goes_when_the_number_changes(qtbot, panel, dialog):
    dialog.id_edit.setText("P01")
    dialog.consent_box.setChecked(True)
    fill_pre(dialog)
    dialog.begin_button.click()
    panel.setup.end_session_now()
    second = panel.setup.new_participant()
    second.number_box.setValue(1)
    second.id_edit.setText("P02")
    second.consent_box.setChecked(True)
    fill_pre(second)
    second.begin_button.click()
    assert second.error.isVisible() and "already taken" in second.error.text()
    second.number_box.setValue(2)
    assert not second.error.isVisible()
    second.begin_button.click()
    assert not second.isVisible()
