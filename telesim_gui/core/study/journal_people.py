"""Who took part and what they answered: pseudonymous participants and questionnaire answers."""

from __future__ import annotations

from telesim_gui.core.study import journal_rows as rows
from telesim_gui.core.study.journal_connection import JournalConnection
from telesim_gui.core.study.journal_rows import now_iso
from telesim_gui.core.study.records import Answer, Participant


class PeopleJournal(JournalConnection):
    # --- participants -------------------------------------------------------------------------

    def add_participant(self, participant: Participant, wall_time: str | None = None) -> Participant:
        """Register a participant and their pre-questionnaire answers. An ID or number already in
        use is refused: two people under one ID would merge their data."""
        pid, number = participant.participant_id, participant.number
        if not rows.PARTICIPANT_ID.match(pid):
            raise ValueError(f"participant ID '{pid}': use letters, digits and - _ . (up to 32), "
                             "a pseudonym such as P07, never a name")
        if isinstance(number, bool) or not isinstance(number, int) or number < 1:
            raise ValueError(f"participant number must be a whole number from 1 (got {number!r})")
        when = wall_time or now_iso()
        with self.transaction():
            if (row := self._one("SELECT number FROM participants WHERE participant_id = ?", (pid,))):
                raise ValueError(f"participant '{pid}' already exists (number {row['number']})")
            if (row := self._one("SELECT participant_id FROM participants WHERE number = ?", (number,))):
                raise ValueError(f"participant number {number} is already taken by '{row['participant_id']}'")
            self._conn.execute("INSERT INTO participants VALUES (?, ?, ?, ?)",
                               (pid, number, int(participant.consent), when))
            for item, value in participant.answers.items():
                self.record_answer(Answer(pid, "", item, str(value)), wall_time=when)
        return self.participant(pid)  # type: ignore[return-value]

    def set_consent(self, participant_id: str, consent: bool) -> None:
        with self.transaction():
            cur = self._conn.execute("UPDATE participants SET consent = ? WHERE participant_id = ?",
                                     (int(consent), participant_id))
            if cur.rowcount == 0:
                raise KeyError(f"no participant '{participant_id}'")

    def participant(self, participant_id: str) -> Participant | None:
        row = self._one("SELECT * FROM participants WHERE participant_id = ?", (participant_id,))
        if row is None:
            return None
        pre = {a.item: a.value for a in self.answers(participant_id) if a.condition == ""}
        return rows.participant(row, pre)

    def participants(self) -> list[Participant]:
        found = self._all("SELECT participant_id FROM participants ORDER BY number")
        return [self.participant(r["participant_id"]) for r in found]  # type: ignore[misc]

    # --- answers ------------------------------------------------------------------------------

    def record_answer(self, answer: Answer, *, session_id: str | None = None, wall_time: str | None = None) -> None:
        with self.transaction():
            self._conn.execute(
                "INSERT INTO answers (participant_id, condition, item, value, session_id, wall_time)"
                " VALUES (?, ?, ?, ?, ?, ?)", (answer.participant_id, answer.condition, answer.item,
                                               str(answer.value), session_id, wall_time or now_iso()))

    def answers(self, participant_id: str | None = None) -> list[Answer]:
        """The latest answer to each item (earlier ones were corrected), pre-questionnaire first."""
        where, args = ("AND participant_id = ?", (participant_id,)) if participant_id else ("", ())
        found = self._all(
            "SELECT * FROM answers WHERE answer_id IN (SELECT max(answer_id) FROM answers"
            f" GROUP BY participant_id, condition, item) {where} ORDER BY participant_id, condition != '', answer_id",
            args)
        return [rows.answer(r) for r in found]
