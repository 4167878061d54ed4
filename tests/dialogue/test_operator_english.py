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


def explained(nlu: NLU, text: str) -> tuple[str, dict, float]:
    """The frame's intent and slots, and the fraction of the tokens its rules span."""
    a = nlu.analyse(text)
    spanned = {k for m in a.explaining for k in m.tokens}
    return a.frame.intent, a.frame.slots, len(spanned) / max(1, len(a.delexicalised))


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("glue the body, no, the head", "execute", {"part": "head"}),
        ("glue the head of the rabbit, i mean the duck", "execute",
         {"part": "head", "figurine": "figurine_three"}),
        ("re-teach the head, actually the body", "adapt", {"part": "body"}),
        ("dots, no, continuous", "set_parameters", {"glue_type": "continuous"}),
        ("set the speed to forty, sorry, fourteen", "set_parameters", {"speed_mm_s": 14.0}),
    ],
)  # fmt: skip
def test_an_order_corrected_in_the_same_sentence_is_the_order_with_the_later_value(
    nlu, text, intent, slots
):
    """A correction said after an order corrects the order, not something said before."""
    got, got_slots, coverage = explained(nlu, text)
    assert (got, got_slots) == (intent, slots) and coverage >= 0.6


def test_a_correction_that_opens_the_sentence_is_still_one(nlu):
    assert frame(nlu, "sorry, i meant the body, not the head") == ("correct", {"part": "body"})
    assert frame(nlu, "no, the head") == ("correct", {"part": "head"})


def test_only_a_derived_task_lists_the_figurines_named(nlu):
    assert frame(nlu, "load the rabbit, er, the bear model") == (
        "load_model",
        {"figurine": "figurine_one"},
    )
    assert frame(nlu, "the duck is like the bear")[1]["figurines"] == [
        "figurine_three",
        "figurine_one",
    ]


@pytest.mark.parametrize(
    ("text", "slots"),
    [
        ("glue the head at 30", {"part": "head", "speed_mm_s": 30.0}),  # was a bare number
        ("glue the outline at thirty, make that twenty", {"part": "outline", "speed_mm_s": 20.0}),
    ],
)
def test_a_number_after_at_is_a_speed(nlu, text, slots):
    assert frame(nlu, text) == ("execute", slots)
