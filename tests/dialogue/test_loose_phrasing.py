"""The NLU on loose phrasings (session 9): what the rules span, not only which intent they give.

The speech recogniser acts on a reading only when the rules explain most of the sentence
(:mod:`apprentice.speech.agreement`), so these tests check the stretch a reading explains
(:attr:`~apprentice.dialogue.nlu.parser.Analysis.explaining`) as well as its frame.
"""

from __future__ import annotations

import random
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.dialogue.lexicon import FILLERS
from apprentice.dialogue.nlu import NLU, RULES
from apprentice.dialogue.nlu.rules import RuleMatcher
from apprentice.dialogue.nlu.template import Template


@pytest.fixture(scope="module")
def nlu() -> NLU:
    return NLU()


def explained(nlu: NLU, text: str) -> tuple[str, dict, float]:
    """The frame's intent and slots, and the fraction of the tokens its rules span."""
    a = nlu.analyse(text)
    spanned = {k for m in a.explaining for k in m.tokens}
    return a.frame.intent, a.frame.slots, len(spanned) / max(1, len(a.delexicalised))


def test_the_longest_alternative_is_taken():
    # a regular expression takes the first alternative that fits: "go" of "go for it"
    template = Template.parse("(go | let us go | go for it)")
    match = template.regex.match("go for it ")
    assert match is not None and match.group() == "go for it "
    assert RuleMatcher().best("go for it".split()).covered == 3


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("thirty", "set_parameters", {"number": 30.0}),
        ("the head", "set_parameters", {"part": "head"}),
        ("continuous", "set_parameters", {"glue_type": "continuous"}),
        ("the rabbit please", "switch_task", {"figurine": "figurine_two"}),
        ("the body and twenty millimetres per second", "set_parameters",
         {"part": "body", "speed_mm_s": 20.0}),
    ],
)  # fmt: skip
def test_a_bare_value_is_an_answer_read_whole(nlu, text, intent, slots):
    """What an operator answers to "Which part?" or "What speed?"."""
    assert explained(nlu, text) == (intent, slots, 1.0)


def test_a_value_inside_a_longer_sentence_is_no_answer(nlu):
    a = nlu.analyse("the head looks a bit odd today")
    assert all(m.rule.name != "value_answer" for m in a.matches)


@pytest.mark.parametrize(
    ("text", "intent"),
    [
        ("please do", "affirm"),
        ("not really", "deny"),
        ("stop right now", "stop"),
        ("okay bye for now", "finish"),
        ("that is enough for now", "finish"),
    ],
)
def test_what_is_left_once_the_fillers_are_dropped_is_still_read(nlu, text, intent):
    """The normaliser drops "please", "really" and "now" before the rules see the sentence."""
    got, _, coverage = explained(nlu, text)
    assert got == intent and coverage >= 0.6


def _filled(words: list[str]) -> str:
    """A sampled expansion as the matcher sees it: slot placeholders as ``<slot>`` tokens."""
    tokens = [re.sub(r"^\{(?:value|([a-z_]+))\}$", lambda m: f"<{m[1] or 'part'}>", w)
              for w in words]  # fmt: skip
    return " ".join(tokens) + " "


def test_no_template_needs_a_word_the_normaliser_drops():
    """Every expansion of every template, once its filler words are dropped (as the normaliser
    drops them), is still matched whole by that template: a template such as "please do"
    could never match what reaches it ("do")."""
    rng = random.Random(0)
    dead = []
    for rule in RULES:
        for template in rule.parsed:
            for _ in range(40):
                words = [w for w in template.sample(rng) if w not in FILLERS]
                if not words or not template.regex.fullmatch(_filled(words)):
                    dead.append((rule.name, template.source))
                    break
    assert not dead


@pytest.mark.parametrize(
    ("text", "spanned"),
    [
        ("that is too fast slow it down", "too fast slow it down"),
        ("go ahead and run the job", "go run the job"),
        ("stop stop stop", "stop stop stop"),
    ],
)
def test_a_thing_said_twice_is_explained_twice(nlu, text, spanned):
    a = nlu.analyse(text)
    tokens = sorted({k for m in a.explaining for k in m.tokens})
    assert " ".join(a.delexicalised[k] for k in tokens) == spanned


def test_settings_and_asides_are_not_counted_as_explained(nlu):
    # "a bit faster" sets adjust=increase, a constant slot the execution's frame lacks; the
    # aside "okay" is counted by the recogniser's content coverage, not here
    intent, slots, coverage = explained(nlu, "glue the head a bit faster")
    assert intent == "execute" and "adjust" not in slots and coverage == pytest.approx(3 / 6)
    assert explained(nlu, "okay glue the head")[2] == pytest.approx(3 / 4)
    # two settings said together are not one reading: here a command whose verb was misheard
    a = nlu.analyse("glue the outside at twenty millimetres per second in continuous mode")
    assert a.frame.intent == "set_parameters"
    assert {m.rule.name for m in a.explaining} == {"set_mode"}  # not "at <speed_mm_s>" too


@pytest.mark.parametrize(
    ("text", "intent"),
    [
        ("let us start teaching", "teach_start"),
        ("you can start recording now", "teach_start"),
        ("let us start again", "restart"),
        ("let us start over from the beginning", "restart"),
        ("let us start", "execute"),
    ],
)
def test_a_lead_in_does_not_turn_an_order_into_an_execution(nlu, text, intent):
    """ "let us start" alone is an execution, but not when teaching or "again" follows."""
    assert nlu.parse(text).intent == intent


_WORDS = ["glue", "the", "head", "stop", "again", "okay", "too", "fast", "slow", "down", "thirty",
          "bear", "not"]  # fmt: skip


@given(st.lists(st.sampled_from(_WORDS), max_size=10))
def test_the_explained_stretches_lie_inside_the_sentence_and_start_with_the_best_match(words):
    a = _FUZZ.analyse(" ".join(words))
    if a.explaining:
        assert a.explaining[0] == a.matches[0]
        assert all(0 <= k < len(a.delexicalised) for m in a.explaining for k in m.tokens)
        best = a.matches[0]
        end = best.start + best.covered
        # of the best match's intent, or a correction said after it ("glue the body, no, the head")
        assert all(
            m.rule.intent == best.rule.intent or (m.rule.intent == "correct" and m.start >= end)
            for m in a.explaining
        )


_FUZZ = NLU()


# ---------------------------------------------------------------- session 10 (dev3's kinds)


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        (
            "would it be possible to switch to the duck",
            "switch_task",
            {"figurine": "figurine_three"},
        ),
        ("do you think you could restart the job", "restart", {}),
        ("i was wondering if you could load the saved model", "load_model", {}),
        ("we need to reconfigure the task", "reconfigure", {}),
        ("i think we should go with dots", "set_parameters", {"glue_type": "point"}),
        ("is it okay to resume the gluing", "resume", {}),
        ("i would like you to stop teaching", "teach_stop", {}),
    ],
)
def test_a_request_frame_is_read_with_the_order(nlu, text, intent, slots):
    """Requests, wishes and suggestions around an order ("could you", "would it be possible to",
    "i think we should") are spanned by the order's match."""
    assert explained(nlu, text) == (intent, slots, 1.0)


def test_a_request_frame_lets_the_longer_order_win(nlu):
    # "i would like to show you" (teaching) against "show you the body again" (re-teaching)
    assert nlu.parse("i would like to show you the body again").intent == "adapt"


@pytest.mark.parametrize(
    ("text", "verb"),
    [
        ("would you mind restarting the job", "restart"),
        ("how about using dots", "use"),
        ("would you mind stopping", "stop"),
    ],
)
def test_a_gerund_after_a_request_is_its_verb(nlu, text, verb):
    assert verb in nlu.normalise(text)


def test_a_gerund_elsewhere_stays_as_it_is(nlu):
    assert nlu.normalise("start gluing") == ["start", "gluing"]


@pytest.mark.parametrize(
    "text", ["do not glue the head", "never start the job", "could you not run the task"]
)
def test_a_negated_order_is_a_refusal_not_the_order(nlu, text):
    intent, slots, coverage = explained(nlu, text)
    assert intent == "deny" and slots == {} and coverage == 1.0


def test_a_negation_does_not_cancel_a_stop_order(nlu):
    assert nlu.parse("stop, do not move").intent == "stop"
    assert nlu.parse("do not stop the robot").intent == "stop"


@pytest.mark.parametrize(
    ("text", "intent"),
    [
        ("thank you, that looked really good", "thanks"),
        ("yes that is what i wanted", "affirm"),
        ("whoops, i meant the head", "correct"),
        ("dots placed 6 mm apart", "set_parameters"),
        ("i want the body glued", "set_parameters"),
        ("start over from scratch", "restart"),
        ("run it again from the beginning", "restart"),
        ("keep going where you left off", "resume"),
        ("the same as before", "repeat"),
        ("the rabbit is like the duck, only the head is different", "derive_task"),
        ("glue the bear like the rabbit but change the body", "derive_task"),
        ("tweak the settings first", "reconfigure"),
        ("move on to the third figurine", "switch_task"),
        ("do you have any suggestions for the spacing", "ask_recommendation"),
        ("take what you recommended", "accept_recommendation"),
        ("pull up the stored model", "load_model"),
        ("list all the stored tasks", "list_tasks"),
        ("what is the present spacing", "status"),
        ("which speed is currently set", "status"),
        ("what words do you understand", "help"),
        ("you can power off", "finish"),
    ],
)
def test_the_kinds_of_english_dev3_found_are_read_whole(nlu, text, intent):
    got, _, coverage = explained(nlu, text)
    assert (got, coverage) == (intent, 1.0)


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("too quick", "set_parameters", {"adjust": "decrease"}),
        ("speed it up", "set_parameters", {"parameter": "speed_mm_s", "adjust": "increase"}),
        ("do not move the machine yet", "stop", {}),
        ("hold on right there", "stop", {}),
        ("let us get started", "execute", {}),
        ("glue around the head", "execute", {"part": "head"}),
        ("put some glue along the outline", "execute", {"part": "outline"}),
        ("thirty mm/s is fine", "set_parameters", {"speed_mm_s": 30.0}),
        ("which spacing works best", "ask_recommendation", {"parameter": "point_spacing_mm"}),
        ("any ideas about the speed", "ask_recommendation", {"parameter": "speed_mm_s"}),
        ("we will go with that", "accept_recommendation", {}),
        ("what jobs do you know", "list_tasks", {}),
        ("how far along are we", "status", {}),
        ("i did not get you", "say_again", {}),
        ("that is it for the day", "finish", {}),
        ("wrap it up", "finish", {}),
        ("pick up from where we stopped", "resume", {}),
        ("continue with the job", "resume", {}),
        ("the body turned out ugly", "adapt", {"part": "body"}),
        ("next up the rabbit", "switch_task", {"figurine": "figurine_two"}),
        ("open the bear model", "load_model", {"figurine": "figurine_one"}),
        ("sorry, 20 mm/s not 30", "correct", {"speed_mm_s": 20.0}),
        ("would you be able to glue the head", "execute", {"part": "head"}),
        ("could you tell me what you are doing", "status", {}),
        ("i reckon we should use dots", "set_parameters", {"glue_type": "point"}),
    ],
)
def test_more_kinds_of_operator_english_are_read_whole(nlu, text, intent, slots):
    """Synonyms, appraisals, embedded questions and request frames found on hand-written
    development lines (session 10), each pinned with a sentence of its own."""
    assert explained(nlu, text) == (intent, slots, 1.0)


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("do not use a line", "deny", {}),
        ("not on the head, on the body", "correct", {"part": "body"}),
    ],
)
def test_a_negated_setting_sets_nothing(nlu, text, intent, slots):
    frame = nlu.parse(text)
    assert (frame.intent, frame.slots) == (intent, slots)


def test_no_template_needs_a_word_the_slot_extractor_takes():
    # "speed [it] up" never matched: the extractor reads "speed" as the parameter first
    from apprentice.dialogue.lexicon import FIGURINE_ALIASES, GLUE_TYPES, PARAMETER_WORDS, PARTS

    slot_words = {w for t in (PARAMETER_WORDS, PARTS, GLUE_TYPES, FIGURINE_ALIASES) for w in t}
    taken = [(r.name, t.source) for r in RULES for t in r.parsed if t.words & slot_words]
    assert not taken


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("ta very much", "thanks", {}),
        ("leave it as it is", "deny", {}),
        ("i said the head, not the body", "correct", {"part": "head"}),
        ("the spacing has to be smaller", "set_parameters",
         {"parameter": "point_spacing_mm", "adjust": "decrease"}),
        ("move a bit faster", "set_parameters", {"adjust": "increase"}),
        ("it is moving too slow", "set_parameters", {"adjust": "increase"}),
        ("rerun the entire job", "restart", {}),
        ("recording finished", "teach_stop", {}),
        ("no more demonstration", "teach_stop", {}),
        ("how can i use it", "help", {}),
        ("wrong, it is the duck", "correct", {"figurine": "figurine_three"}),
        ("that was the demonstration", "teach_stop", {}),
    ],
)  # fmt: skip
def test_kinds_the_check_lines_found_are_read_whole(nlu, text, intent, slots):
    """The third round's kinds (a corrected value with the one it replaces, a setting that
    "needs to be" lower, the teaching noun before "done", ...), each with a sentence of its own."""
    assert explained(nlu, text) == (intent, slots, 1.0)


def test_numbers_said_in_a_row_are_not_one_number(nlu):
    # a self-correction "thirty, twenty" was read as fifty
    assert nlu.normalise("thirty twenty") == ["30", "20"]
    assert nlu.normalise("one hundred twenty five") == ["125"]
    frame = nlu.parse("not forty, thirty millimetres per second")
    assert (frame.intent, frame.slots) == ("correct", {"speed_mm_s": 30.0})


def test_a_negated_setting_does_not_outrank_a_correction(nlu):
    # "not <speed_mm_s>" is both a correction's start and a negated speed setting
    assert nlu.parse("no, not 20 mm/s").intent == "correct"
    assert nlu.parse("what have you learnt").intent == "list_tasks"  # the British spelling


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("go on from where we were", "resume", {}),
        ("absolutely not", "deny", {}),
        ("glue the entire duck", "execute", {"figurine": "figurine_three", "part": "outline"}),
        ("begin the job all over again", "restart", {}),
        ("go for dots", "set_parameters", {"glue_type": "point"}),
        ("say 15 mm/s", "set_parameters", {"speed_mm_s": 15.0}),
        ("the head is wrong, let me teach it again", "adapt", {"part": "head"}),
        ("let us reconfigure the task", "reconfigure", {}),
    ],
)
def test_the_second_check_lines_kinds_are_read_whole(nlu, text, intent, slots):
    assert explained(nlu, text) == (intent, slots, 1.0)


def test_were_is_no_contraction(nlu):
    # "(you|we|they)'?re" wrote "were" out as "we are"
    assert nlu.normalise("you were right") == ["you", "were", "right"]
    assert nlu.normalise("we're done") == ["we", "are", "done"]


@pytest.mark.parametrize(
    ("text", "intent", "slots"),
    [
        ("shall we move onto the bear", "switch_task", {"figurine": "figurine_one"}),
        ("points one millimetre apart", "set_parameters",
         {"glue_type": "point", "point_spacing_mm": 1.0}),
        ("glue the body at twelve millimeter per second", "execute",
         {"part": "body", "speed_mm_s": 12.0}),
    ],
)  # fmt: skip
def test_onto_and_singular_units_are_read(nlu, text, intent, slots):
    # Whisper writes "onto" where the templates say "on to", and a unit in the singular as often
    # as not; the recogniser knows the singular unit words too (tests/speech/test_pipeline.py)
    frame = nlu.parse(text)
    assert (frame.intent, frame.slots) == (intent, slots)
