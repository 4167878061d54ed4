"""The NLU: pre-processing, slots, rules, fallback, the held-out set and fuzzing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.dialogue.nlu import INTENTS, NLU, RULES
from apprentice.dialogue.nlu.corpus import (
    generate_utterances,
    jsgf,
    number_to_words,
    operator_sentences,
    vocabulary,
)
from apprentice.dialogue.nlu.evaluation import evaluate, load_labelled, novel
from apprentice.dialogue.nlu.template import Template

HELDOUT = Path(__file__).with_name("heldout.jsonl")


@pytest.fixture(scope="module")
def nlu() -> NLU:
    return NLU()


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        (
            "glue the head at 30 millimetres per second, point mode",
            "execute",
            {"part": "head", "speed_mm_s": 30.0, "glue_type": "point"},
        ),
        ("no, point gluing", "correct", {"glue_type": "point"}),
        ("3 cm/s, cont.", "set_parameters", {"speed_mm_s": 30.0, "glue_type": "continuous"}),
        ("thirty five millimeters a second", "set_parameters", {"speed_mm_s": 35.0}),
        ("ninety five mm/s", "set_parameters", {"speed_mm_s": 95.0}),
        ("one hundred millimetres apart", "set_parameters", {"point_spacing_mm": 100.0}),
        ("twelve point five mm/s", "set_parameters", {"speed_mm_s": 12.5}),
        ("2,5 cm/s", "set_parameters", {"speed_mm_s": 25.0}),
        ("take the bear", "switch_task", {"figurine": "figurine_one"}),
        ("switch to figurine two", "switch_task", {"figurine": "figurine_two"}),
        ("the third figurine", "switch_task", {"figurine": "figurine_three"}),
        ("stop teaching", "teach_stop", {}),
        ("stop, the speed is wrong, set it to 20 mm/s", "stop", {"speed_mm_s": 20.0}),
        ("yes, glue the outline", "execute", {"part": "outline"}),
        ("not continuous but point", "correct", {"glue_type": "point"}),
        (
            "use points 5 mm apart",
            "set_parameters",
            {"glue_type": "point", "point_spacing_mm": 5.0},
        ),
        (
            "what speed do you recommend for point gluing",
            "ask_recommendation",
            {"parameter": "speed_mm_s", "glue_type": "point"},
        ),
        ("reteach the haed", "adapt", {"part": "head"}),
        ("glue teh outlin", "execute", {"part": "outline"}),
        ("whats the status", "status", {}),
        ("glue the rabbit's head", "execute", {"figurine": "figurine_two", "part": "head"}),
        ("load the learned model for the teddy bear", "load_model", {"figurine": "figurine_one"}),
        ("a bit faster", "set_parameters", {"adjust": "increase"}),
        ("thirty", "set_parameters", {"number": 30.0}),
    ],
)
def test_examples(nlu, text, intent, slots):
    frame = nlu.parse(text)
    assert (frame.intent, frame.slots) == (intent, slots)


def test_stop_is_urgent_and_json(nlu):
    frame = nlu.parse("STOP!")
    assert frame.intent == "stop" and frame.urgent
    assert json.loads(frame.to_json())["intent"] == "stop"
    assert frame.to_dict() == {"intent": "stop", "slots": {}}


def test_common_words_are_not_corrected_into_domain_words(nlu):
    # "here" is one edit from "hare" (the rabbit) and "bad" from "bead" (continuous glue)
    assert nlu.normalise("what is going on here") == ["what", "is", "going", "on", "here"]
    assert "figurine" not in nlu.parse("what is going on here").slots
    assert nlu.parse("that was bad").slots == {}


def test_a_lone_one_stays_a_word(nlu):
    assert nlu.normalise("another one") == ["another", "one"]
    assert nlu.normalise("figurine one") == ["figurine", "1"]
    assert nlu.normalise("one mm/s") == ["1", "mm/s"]


def test_out_of_domain_is_unknown_or_low_confidence(nlu):
    frame = nlu.parse("xyzzy plugh")
    assert frame.intent == "unknown" and frame.source == "none"


@pytest.mark.parametrize(
    ("text", "intent"),
    [
        ("the lesson is complete", "teach_stop"),  # "teaching is complete" is read (session 10)
        ("time for a demonstration", "teach_start"),  # "guide the arm" is read (session 10)
        ("please proceed with the adhesive job", "execute"),
    ],
)
def test_classifier_catches_what_the_rules_miss(nlu, text, intent):
    analysis = nlu.analyse(text)
    assert not analysis.matches  # no template covers these
    assert analysis.frame.source == "classifier" and analysis.frame.intent == intent
    assert NLU(use_classifier=False).parse(text).intent == "unknown"


def test_heldout_accuracy(nlu):
    rows = load_labelled(HELDOUT)
    assert len(rows) >= 200
    score = evaluate(nlu, rows)
    assert score.intent_accuracy >= 0.9, score.errors
    assert score.slot_f1 >= 0.9, score.errors


def test_blind_set_accuracy(nlu):
    # a second hand-written set, scored after the grammar was frozen against the first one
    score = evaluate(nlu, load_labelled(HELDOUT.with_name("heldout_blind.jsonl")))
    assert score.n >= 100
    assert score.intent_accuracy >= 0.9, score.errors
    assert score.slot_f1 >= 0.9, score.errors


def test_heldout_generalises_beyond_the_grammars_own_sentences(nlu):
    # short commands ("yes", "stop") are also sentences of the grammar; most of the set is not
    rows = load_labelled(HELDOUT)
    unseen = novel(rows)
    assert len(unseen) >= 0.6 * len(rows)
    score = evaluate(nlu, unseen)
    assert score.intent_accuracy >= 0.85, score.errors
    assert score.slot_f1 >= 0.85, score.errors


def test_grammar_understands_what_it_generates(nlu):
    data = generate_utterances(600, seed=7)
    right = sum(nlu.parse(t).intent == f.intent for t, f in data)
    slots = sum(nlu.parse(t).slots == f.slots for t, f in data)
    assert right / len(data) > 0.9
    assert slots / len(data) > 0.9


def test_generation_is_deterministic_and_spoken_form_has_no_digits():
    assert generate_utterances(50, seed=3) == generate_utterances(50, seed=3)
    spoken = generate_utterances(300, seed=1, spoken=True)
    assert not any(ch.isdigit() for text, _ in spoken for ch in text)
    with pytest.raises(ValueError, match="n must be"):
        generate_utterances(-1)


def test_corpus_sentences_and_vocabulary(nlu):
    sentences = operator_sentences()
    assert len(sentences) >= 40
    vocab = vocabulary()
    for s in sentences:
        assert nlu.parse(s).source == "rules", s
        assert set(s.split()) <= vocab, s
    assert {"glue", "millimetres", "continuous", "bear", "stop"} <= vocab


def test_jsgf_has_a_public_rule_per_grammar_rule():
    text = jsgf()
    assert text.startswith("#JSGF V1.0;")
    assert text.count("public <") == len(RULES)
    assert text.count("(") == text.count(")") and text.count("[") == text.count("]")


def test_jsgf_loads_in_pocketsphinx_and_accepts_spoken_commands(tmp_path):
    from pocketsphinx import Jsgf, LogMath

    path = tmp_path / "apprentice.jsgf"
    path.write_text(jsgf())
    grammar = Jsgf(str(path))  # a token pocketsphinx cannot read ("=") failed here
    fsg = grammar.build_fsg(grammar.get_rule("apprentice.set_to"), LogMath(), 7.5)
    assert fsg.accept("set the speed to twenty millimetres per second")
    assert fsg.accept("the speed twenty millimetres per second")  # typed "the speed = 20 mm/s"


def test_grammar_is_large_enough_and_consistent():
    assert len(RULES) >= 42
    assert {r.intent for r in RULES} == set(INTENTS)
    for rule in RULES:
        for t in rule.parsed:
            assert t.slots <= {
                "speed_mm_s",
                "point_spacing_mm",
                "glue_type",
                "part",
                "figurine",
                "parameter",
                "number",
                "value",
            }, rule.name


@pytest.mark.parametrize("bad", ["(a | b", "a ]", "[ ]", "a | | b", "", "a {Bad} b"])
def test_template_errors_name_the_template(bad):
    with pytest.raises(ValueError, match="template"):
        Template.parse(bad)


def test_number_words():
    assert number_to_words(0) == "zero"
    assert number_to_words(35) == "thirty five"
    assert number_to_words(120) == "one hundred and twenty"
    assert number_to_words(12.5) == "twelve point five"
    with pytest.raises(ValueError):
        number_to_words(1000)


def test_non_string_is_a_type_error(nlu):
    with pytest.raises(TypeError, match="text must be a str"):
        nlu.parse(42)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_fuzz_nlu_never_crashes(text):
    frame = _FUZZ_NLU.parse(text)
    assert frame.intent in INTENTS or frame.intent == "unknown"
    json.loads(frame.to_json())


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.sampled_from([*sorted(vocabulary()), "30", "2.5", ",", "!", "mm/s"]), max_size=15)
)
def test_fuzz_domain_word_salad(words):
    frame = _FUZZ_NLU.parse(" ".join(words))
    assert frame.intent in INTENTS or frame.intent == "unknown"


_FUZZ_NLU = NLU()


def test_a_match_knows_the_first_token_it_spans():
    from apprentice.dialogue.nlu.rules import RuleMatcher

    match = RuleMatcher().best("okay you can start gluing for me".split())
    assert match is not None and match.rule.name == "execute_glue"
    assert (match.start, match.covered) == (1, 4)  # "you can | start gluing": its request frame
