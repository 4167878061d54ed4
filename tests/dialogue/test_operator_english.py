"""The NLU on the kinds of operator English of session 11's development set (dev4): negated
wishes, terse and hedged orders, self-corrections, questions about the robot's state."""

from __future__ import annotations

import pytest

from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.nlu.grammar import NEGATED
from apprentice.dialogue.nlu.rules import NEGATABLE, refusals


@pytest.fixture(scope="module")
def nlu() -> NLU:
    return NLU()


def frame(nlu: NLU, text: str) -> tuple[str, dict]:
    parsed = nlu.parse(text)
    return parsed.intent, parsed.slots


@pytest.mark.parametrize(
    "text",
    [
        "i do not want you to glue the body",  # was a correction to the body
        "please do not load the duck model",  # was a correction to the duck
        "i would not switch to the bear yet",
        "there is no need to redo the head",
        "we do not need to run the task",
    ],
)
def test_a_negated_order_or_wish_refuses_and_sets_nothing(nlu, text):
    assert frame(nlu, text) == ("deny", {})


def test_a_value_said_after_a_negated_setting_is_still_a_correction(nlu):
    assert frame(nlu, "not on the head, on the body") == ("correct", {"part": "body"})
    assert frame(nlu, "no, do not use dots, use a line") == (
        "correct",
        {"glue_type": "continuous"},
    )


def test_a_grammar_without_a_refusal_for_a_negatable_priority_fails_at_once():
    assert set(refusals()) >= set(NEGATABLE)
    settings_only = tuple(r for r in NEGATED if r.priority != 2)
    with pytest.raises(ValueError, match=r"priority \[2\]"):
        refusals(settings_only)
