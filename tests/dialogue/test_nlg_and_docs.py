"""The NLG's sentence variation, and the generated documentation."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from apprentice.dialogue import diagram
from apprentice.dialogue.nlg import NLG, describe_parameters, realise
from apprentice.dialogue.nlu import INTENTS
from apprentice.dialogue.states import STATES
from apprentice.messages import Recommendation, TaskParameters, Violation

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({}, "I will glue the head."),
        ({"tense": "perfect"}, "I have glued the head."),
        ({"tense": "progressive"}, "I am gluing the head."),
        ({"tense": "past"}, "I glued the head."),
        ({"tense": "present", "subject": "the robot"}, "The robot glues the head."),
        ({"mood": "question"}, "Shall I glue the head?"),
        ({"mood": "question", "subject": "you"}, "Will you glue the head?"),
        ({"mood": "question", "tense": "perfect"}, "Have I glued the head?"),
        ({"mood": "command"}, "Glue the head."),
        ({"mood": "command", "negated": True}, "Do not glue the head."),
        ({"negated": True, "subject": "we"}, "We will not glue the head."),
    ],
)
def test_realise_varies_tense_mood_and_subject(kwargs, expected):
    assert realise("glue", "the head", **kwargs) == expected


def test_realise_varies_the_verb_and_rejects_unknown_ones():
    assert (
        realise("teach", "the task", subject="you", tense="perfect") == "You have taught the task."
    )
    assert realise("learn", "the task", tense="past", mood="question") == "Did I learn the task?"
    with pytest.raises(ValueError, match="verb must be one of"):
        realise("fly", "away")
    with pytest.raises(ValueError, match="tense"):
        realise("glue", "it", tense="pluperfect")


def test_task_descriptions():
    obj, more = describe_parameters(
        TaskParameters(figurine="figurine_two", glue_type="continuous", speed_mm_s=12.5)
    )
    assert obj == "the rabbit"
    assert more == ["at 12.5 millimetres per second", "with a continuous bead of glue"]
    p = TaskParameters(
        figurine="figurine_one", part="body", speed_mm_s=20, glue_type="point", point_spacing_mm=8
    )
    assert NLG().propose(p) == (
        "Shall I glue the body of the bear at 20 millimetres per second "
        "with glue points 8 millimetres apart?"
    )


def test_violations_are_explained_with_recommendations():
    v = Violation(
        code="speed_out_of_range",
        path="speed_mm_s",
        params={},
        text="80 millimetres per second is too fast for point gluing.",
    )
    rec = Recommendation(
        parameter="speed_mm_s",
        value=15,
        unit="mm/s",
        glue_type="point",
        material="wood",
        minimum=5,
        maximum=30,
    )
    text = NLG().violations([v], [rec])
    assert "too fast for point gluing" in text
    assert (
        "For point gluing on wood I recommend a speed of 15 millimetres per second "
        "(between 5 and 30)." in text
    )
    assert NLG().violations([]) == ""
    assert "no recommendation" in NLG().recommendation([])


def test_the_seed_makes_wording_reproducible():
    assert [NLG(seed=3).introduction() for _ in range(2)] == [NLG(seed=3).introduction()] * 2
    wordings = {NLG(seed=s).acknowledge() for s in range(20)}
    assert len(wordings) > 1


def test_diagram_and_table_are_generated_from_the_code(tmp_path):
    written = diagram.write(tmp_path)
    assert all(p.exists() and p.stat().st_size > 0 for p in written)
    dot = (tmp_path / "dialogue_states.dot").read_text()
    for state in STATES:
        assert f'"{state}"' in dot
    # the committed copy is up to date with the table in the code
    assert (DOCS / "dialogue_transitions.md").read_text() == (
        tmp_path / "dialogue_transitions.md"
    ).read_text()
    assert (DOCS / "dialogue_states.dot").read_text() == dot


def test_every_intent_is_documented():
    text = (DOCS / "dialogue.md").read_text()
    documented = set(re.findall(r"^\| `([a-z_]+)` \|", text, flags=re.MULTILINE))
    assert set(INTENTS) | {"unknown"} <= documented
