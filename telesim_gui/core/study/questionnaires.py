"""Questionnaires as data: items with a prompt, a scale and its anchors, so a dialog can be built
from them and an answer checked against them without either knowing the other.

The built-in instruments are the paper's pre-questionnaire, the Single Ease Question (SEQ),
the System Usability Scale (SUS, Brooke 1996) and the NASA-TLX (raw, unweighted: Hart 2006).
A protocol names them or writes its own items in the same shape.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Literal

from pydantic import Field, field_validator, model_validator

from telesim_gui.core.config.types import Section, unique_or_raise

ItemKind = Literal["scale", "number", "choice", "text"]
ItemId = str  # lower_snake_case: it becomes the `item` column of questionnaire.csv


def _identifier(text: str, joiners: str) -> str:
    """Lower-case letters, digits and `joiners`, starting with a letter: safe as a CSV value."""
    if not re.fullmatch(rf"[a-z][a-z0-9{re.escape(joiners)}]*", text):
        raise ValueError(f"'{text}' must be lower-case letters, digits and {' or '.join(joiners)}, "
                         "starting with a letter")
    return text


class Item(Section):
    """One question. `scale` and `number` take integers in [min, max] (a scale has anchors and is
    shown as buttons or a slider); `choice` takes one of `options`; `text` takes free text."""

    id: ItemId
    prompt: str = Field(min_length=1)
    kind: ItemKind = "scale"
    min: int | None = None
    max: int | None = None
    step: int = Field(1, gt=0, description="allowed values are min, min + step, …")
    anchors: dict[int, str] = Field({}, description="value → label, e.g. {1: Very difficult, 7: Very easy}")
    options: list[str] = []
    required: bool = True

    @field_validator("id")
    @classmethod
    def _snake_case(cls, item_id: str) -> str:
        return _identifier(item_id, "_")

    @model_validator(mode="after")
    def _consistent(self) -> Item:
        if self.kind in ("scale", "number"):
            if self.min is None or self.max is None:
                raise ValueError(f"a {self.kind} item needs both min and max")
            if self.min >= self.max:
                raise ValueError(f"min ({self.min}) must be below max ({self.max})")
            outside = [v for v in self.anchors if not self.min <= v <= self.max]
            if outside:
                raise ValueError(f"anchors {outside} lie outside [{self.min}, {self.max}]")
        elif self.min is not None or self.max is not None or self.anchors:
            raise ValueError(f"a {self.kind} item has no min, max or anchors")
        if self.kind == "choice" and len(set(self.options)) < 2:
            raise ValueError("a choice item needs at least two different options")
        if self.kind != "choice" and self.options:
            raise ValueError(f"only a choice item has options (this one is {self.kind})")
        return self

    def parse(self, value: object) -> str:
        """The answer as stored (a string), or ValueError saying what is wrong with it."""
        if self.kind in ("scale", "number"):
            if isinstance(value, bool) or not isinstance(value, int | str | float):
                raise ValueError(f"{self.id}: needs a whole number (got {value!r})")
            try:
                number = float(value)
            except ValueError:
                raise ValueError(f"{self.id}: needs a whole number (got {value!r})") from None
            assert self.min is not None and self.max is not None
            if not number.is_integer() or not self.min <= number <= self.max or (number - self.min) % self.step:
                step = f" in steps of {self.step}" if self.step > 1 else ""
                raise ValueError(f"{self.id}: must be a whole number from {self.min} to {self.max}{step} "
                                 f"(got {value!r})")
            return str(int(number))
        text = str(value).strip()
        if self.kind == "choice" and text not in self.options:
            raise ValueError(f"{self.id}: must be one of {', '.join(self.options)} (got {value!r})")
        if self.required and not text:
            raise ValueError(f"{self.id}: needs an answer")
        return text


class Questionnaire(Section):
    name: str
    title: str = Field(min_length=1)
    instructions: str = ""
    items: list[Item] = Field(min_length=1)

    @field_validator("name")
    @classmethod
    def _plain_name(cls, name: str) -> str:
        return _identifier(name, "_-")

    @field_validator("items")
    @classmethod
    def _unique_ids(cls, items: list[Item]) -> list[Item]:
        unique_or_raise((i.id for i in items), "item ids")
        return items


def parse_answers(questionnaires: list[Questionnaire], answers: Mapping[str, object]) -> dict[str, str]:
    """Every answer checked against its item: {item id: stored value}, or ValueError listing each
    missing, unknown or invalid answer on a line of its own. Optional items left out are skipped."""
    items = {item.id: item for q in questionnaires for item in q.items}
    problems = [f"{key}: not an item of {', '.join(q.name for q in questionnaires)}"
                for key in answers if key not in items]
    parsed: dict[str, str] = {}
    for item_id, item in items.items():
        value = answers.get(item_id)
        if value is None or (isinstance(value, str) and not value.strip()):
            if item.required:
                problems.append(f"{item_id}: needs an answer")
            continue
        try:
            parsed[item_id] = item.parse(value)
        except ValueError as exc:
            problems.append(str(exc))
    if problems:
        raise ValueError("\n".join(problems))
    return parsed


def _likert(item_id: str, prompt: str, lo: int, hi: int, low: str, high: str, step: int = 1) -> dict:
    return {"id": item_id, "prompt": prompt, "kind": "scale", "min": lo, "max": hi, "step": step,
            "anchors": {lo: low, hi: high}}


PRE = {
    "name": "telesim-pre", "title": "About you",
    "instructions": "No names are stored: you are known by your participant ID only.",
    "items": [
        {"id": "age", "prompt": "Age (years)", "kind": "number", "min": 18, "max": 99},
        {"id": "gender", "prompt": "Gender", "kind": "choice",
         "options": ["female", "male", "non-binary", "other", "prefer not to say"]},
        # The paper's scale runs from experienced (1) to none (5): kept so results compare.
        _likert("vr_experience", "How much experience do you have with virtual reality?",
                1, 5, "Experienced", "No experience"),
        _likert("robot_experience", "How much experience do you have with robots?",
                1, 5, "Experienced", "No experience"),
    ],
}

SEQ = {
    "name": "seq", "title": "Single Ease Question",
    "items": [_likert("seq", "Overall, how difficult or easy was the task to complete?",
                      1, 7, "Very difficult", "Very easy")],
}

_SUS_STATEMENTS = (
    "I think that I would like to use this system frequently.",
    "I found the system unnecessarily complex.",
    "I thought the system was easy to use.",
    "I think that I would need the support of a technical person to be able to use this system.",
    "I found the various functions in this system were well integrated.",
    "I thought there was too much inconsistency in this system.",
    "I would imagine that most people would learn to use this system very quickly.",
    "I found the system very cumbersome to use.",
    "I felt very confident using the system.",
    "I needed to learn a lot of things before I could get going with this system.",
)
SUS = {
    "name": "sus", "title": "System Usability Scale",
    "items": [_likert(f"sus_{k}", text, 1, 5, "Strongly disagree", "Strongly agree")
              for k, text in enumerate(_SUS_STATEMENTS, start=1)],
}

_TLX_SUBSCALES = (
    ("tlx_mental", "Mental demand: how mentally demanding was the task?", "Very low", "Very high"),
    ("tlx_physical", "Physical demand: how physically demanding was the task?", "Very low", "Very high"),
    ("tlx_temporal", "Temporal demand: how hurried or rushed was the pace of the task?", "Very low", "Very high"),
    ("tlx_performance", "Performance: how successful were you in accomplishing what you were asked to do?",
     "Perfect", "Failure"),
    ("tlx_effort", "Effort: how hard did you have to work to accomplish your level of performance?",
     "Very low", "Very high"),
    ("tlx_frustration", "Frustration: how insecure, discouraged, irritated, stressed and annoyed were you?",
     "Very low", "Very high"),
)
NASA_TLX = {
    "name": "nasa_tlx", "title": "NASA Task Load Index",
    "items": [_likert(item_id, prompt, 0, 100, low, high, step=5) for item_id, prompt, low, high in _TLX_SUBSCALES],
}

BUILTIN: dict[str, dict] = {q["name"]: q for q in (PRE, SEQ, SUS, NASA_TLX)}


def builtin(name: str) -> Questionnaire:
    return Questionnaire.model_validate(BUILTIN[name])


def sus_score(answers: Mapping[str, object]) -> float:
    """The 0–100 SUS score: odd (positive) items count value − 1, even ones 5 − value, sum × 2.5."""
    total = 0
    for k in range(1, 11):
        value = int(answers[f"sus_{k}"])  # type: ignore[call-overload]
        total += value - 1 if k % 2 else 5 - value
    return total * 2.5


def raw_tlx(answers: Mapping[str, object]) -> float:
    """Raw (unweighted) NASA-TLX: the mean of the six 0–100 subscales."""
    return sum(float(answers[item_id]) for item_id, *_ in _TLX_SUBSCALES) / len(_TLX_SUBSCALES)  # type: ignore[arg-type]
