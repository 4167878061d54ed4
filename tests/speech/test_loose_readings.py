"""Loose readings (session 8, round 2): content coverage, and the rule taking loose phrasings."""

import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.speech.agreement import AgreementRule, Case, Parse, Reading, agree, outcome
from apprentice.speech.calibration import choose, loose_sweep, refusal_reason
from apprentice.speech.coverage import FUNCTION_WORDS, content_coverage, template_words
from apprentice.speech.pipeline import SpeechPipeline

EXECUTE = ("execute", (("part", "body"),))
HELP = ("help", ())
LOOSE = AgreementRule(min_agreement=0.7, min_coverage=0.6, min_content_coverage=0.8)


def loose_parse(key, coverage=0.4, content=1.0, span=3):
    return Parse("t", key, True, True, coverage, content, span)


def test_function_words_outside_the_span_do_not_count_but_content_words_do():
    # "could you glue the <part> of the <figurine> for me": span "glue the <part>"
    tokens = "could you glue the <part> of the <figurine> for me".split()
    assert content_coverage(tokens, range(2, 5)) == 1.0
    # "do not glue the <part>": the negation is a content word
    assert content_coverage("do not glue the <part>".split(), range(2, 5)) == pytest.approx(3 / 4)
    # a word of the matched template outside its span is explained, another word is not
    help_tokens = "i need some help here".split()
    assert content_coverage(help_tokens, {3}) == pytest.approx(1 / 2)
    assert content_coverage(help_tokens, {3}, frozenset({"need"})) == 1.0
    assert content_coverage(help_tokens, ()) == 0.0  # nothing spanned: nothing covered


def test_a_request_frame_is_explained_but_not_counted_as_read():
    # "would you mind | glue the <part> a bit slower": "mind" is explained by the frame, the
    # frame's three tokens do not outweigh the unexplained "slower"
    tokens = "would you mind glue the <part> a bit slower".split()
    assert content_coverage(tokens, range(3, 6), framed=range(3)) == pytest.approx(3 / 4)
    assert content_coverage(tokens, range(3, 6)) == pytest.approx(3 / 5)  # "mind" unexplained


@given(st.lists(st.sampled_from(["glue", "the", "not", "you", "<part>", "bear", "for"]),
                min_size=1, max_size=8), st.data())  # fmt: skip
def test_content_coverage_is_a_fraction_at_least_the_token_coverage(tokens, data):
    spanned = data.draw(st.sets(st.integers(0, len(tokens) - 1), min_size=1))
    c = content_coverage(tokens, spanned)
    assert len(spanned) / len(tokens) <= c <= 1.0
    if all(t in FUNCTION_WORDS for k, t in enumerate(tokens) if k not in spanned):
        assert c == 1.0


def test_template_words_leave_out_the_slot_placeholders():
    assert template_words("(glue | put glue on) [the] {part}") == {"glue", "put", "on", "the"}


def test_a_loose_reading_counts_only_with_content_coverage_and_a_long_enough_span():
    parse = loose_parse(HELP)
    assert not AgreementRule(min_coverage=0.6).complete(parse)  # strict rule: not complete
    assert LOOSE.complete(parse) and LOOSE.loose(parse) and not LOOSE.strict(parse)
    assert not LOOSE.complete(loose_parse(HELP, content=0.7))
    assert not LOOSE.complete(loose_parse(HELP, span=1))  # "again" alone explains little
    assert not LOOSE.complete(dataclasses.replace(parse, rules=False))


def test_a_command_that_moves_the_arm_is_not_acted_on_a_loose_reading_below_its_threshold():
    def verdict(key, p):
        return agree([Reading(p, -0.5, loose_parse(key)), Reading(1 - p, -0.5,
                      Parse("u", ("deny", ()), False, True, 0.0))], LOOSE)  # fmt: skip

    assert verdict(HELP, 0.8).act  # a question: agreement 0.8 >= 0.7 is enough
    assert not verdict(EXECUTE, 0.8).act  # it would glue: 0.9 needed
    assert verdict(EXECUTE, 0.95).act
    strict = Reading(0.8, -0.5, Parse("t", EXECUTE, True, True, 1.0, 1.0, 3))
    assert agree([strict], LOOSE).act  # read strictly, the usual threshold


def test_refusing_what_is_no_command_is_right_and_reasons_are_named():
    nothing = Case((), ("unknown", ()))
    assert outcome(nothing, LOOSE) == "right"
    assert refusal_reason(nothing, LOOSE) == "nothing heard"
    split = Case((Reading(0.5, -0.5, loose_parse(HELP)),), HELP)
    assert outcome(split, LOOSE) == "refused" and refusal_reason(split, LOOSE) == "agreement"
    short = Case((Reading(1.0, -0.5, loose_parse(HELP, content=0.5)),), HELP)
    assert refusal_reason(short, LOOSE) == "coverage"
    classifier = Case((Reading(1.0, -0.5, Parse("t", HELP, False, True, 0.0)),), HELP)
    assert refusal_reason(classifier, LOOSE) == "no rule"
    assert refusal_reason(Case((Reading(1.0, -0.5, loose_parse(HELP)),), HELP), LOOSE) is None


def test_the_choice_under_a_ceiling_never_takes_a_rule_with_more_wrong_commands():
    # rows (rule, right, refused, wrong) of two sets; rule 1 has the most utility but more
    # wrong commands on the second set than the ceiling
    a = [(0, 50.0, 48.0, 2.0), (1, 60.0, 37.0, 1.0), (2, 52.0, 46.0, 2.0)]
    b = [(0, 50.0, 48.0, 2.0), (1, 60.0, 37.0, 3.0), (2, 52.0, 46.0, 2.0)]
    assert choose([a, b]) == 1
    assert choose([a, b], ceiling=[2.0, 2.0]) == 2
    with pytest.raises(ValueError):
        choose([a, b], ceiling=[0.5, 0.5])


def test_the_loose_sweep_keeps_the_base_rule_and_tries_it_without_loose_readings():
    base = AgreementRule(min_agreement=0.7, min_word_logprob=-1.5, max_change=0.5)
    rules = loose_sweep(base)
    assert base in rules and len(set(rules)) == len(rules)
    assert all(r.min_word_logprob == -1.5 and r.max_change == 0.5 for r in rules)


def test_the_pipeline_reads_a_polite_order_loosely_and_a_negated_one_not():
    from apprentice.speech.pipeline import WHISPER_RULE, SpeechPipeline

    pipeline = SpeechPipeline(search="whisper")
    polite = pipeline.parse("okay could you glue the body of the duck for me")
    assert polite.coverage < WHISPER_RULE.min_coverage <= polite.content_coverage == 1.0
    # "could you | glue the body": the request frame is explained, but not counted as read
    assert WHISPER_RULE.loose(polite) and polite.intent == "execute" and polite.span == 3
    negated = pipeline.parse("do not glue the body of the duck")
    assert not (negated.intent == "execute" and WHISPER_RULE.complete(negated))


@pytest.mark.parametrize(
    "name", ["dev_paraphrases.tsv", "dev2_paraphrases.tsv", "dev3_paraphrases.tsv"]
)
def test_the_development_paraphrases_cover_every_intent_and_non_commands(name):
    from apprentice.dialogue.nlu.grammar import RULES
    from apprentice.speech.crossbench import bench_sentences
    from apprentice.speech.domain import DATA_DIR

    lines = bench_sentences(DATA_DIR / name)
    intents = {frame["intent"] for _, frame, _ in lines}
    assert intents == {r.intent for r in RULES} | {"unknown"}
    assert sum(frame["intent"] == "unknown" for _, frame, _ in lines) >= 15
    assert all(kind == "paraphrase" for *_, kind in lines)
    assert all(kind == "operator" for *_, kind in bench_sentences("operator"))


def test_the_second_development_set_writes_its_frames_as_the_nlu_does():
    """Gold slots of ``dev2_paraphrases.tsv`` (session 9) in the NLU's names and value types:
    numbers as floats (``frame_key`` compares ``str`` of them), canonical words from the
    lexicon; no command carries no slots."""
    from apprentice.dialogue import lexicon
    from apprentice.speech.crossbench import read_paraphrases
    from apprentice.speech.domain import DATA_DIR

    words = {
        "glue_type": set(lexicon.GLUE_TYPES.values()),
        "part": set(lexicon.PARTS.values()),
        "figurine": set(lexicon.FIGURINE_NAMES),
        "parameter": set(lexicon.PARAMETER_WORDS.values()),
        "adjust": {"increase", "decrease"},
        "derive_order": {"source_first", "target_first"},
    }
    pairs = read_paraphrases(DATA_DIR / "dev2_paraphrases.tsv")
    assert len(pairs) >= 120
    for sentence, frame in pairs:
        slots = frame["slots"]
        assert sentence == sentence.lower().strip() and "," not in sentence, sentence
        assert frame["intent"] != "unknown" or not slots, sentence
        for slot, value in slots.items():
            if slot in ("speed_mm_s", "point_spacing_mm", "number"):
                assert isinstance(value, float) and value > 0, sentence
            elif slot == "figurines":
                assert len(value) == 2 and set(value) <= words["figurine"], sentence
            else:
                assert value in words[slot], sentence


@pytest.mark.parametrize(
    "sentence",
    [
        "glue the outline at twenty millimetres per second in continuous mode",
        "glue the head in point mode with five millimetre spacing",
        "glue the bear figurine at ten millimetres per second",
        "use point glue",
    ],
)
def test_a_noun_naming_the_slot_before_it_is_explained(sentence):
    """A command with several slots is read whole: "continuous mode", "point glue" and "the
    bear figurine" name their slot, and the real pipeline's NLU gives each full content
    coverage (a noun after another slot, or alone, still counts against the reading)."""
    pipeline = SpeechPipeline()
    assert pipeline.parse(sentence).content_coverage == 1.0
    assert content_coverage(["<part>", "mode"], {0}) == 0.5
    assert content_coverage(["<glue_type>", "mode"], {0}) == 1.0


def test_a_loose_correction_counts_only_for_a_frame_heard_complete_in_the_list():
    """The 1-best, heard right, is a command with several slots (loose by token coverage);
    the 2nd is heard wrong ("outside") and corrected into the 1-best's frame: the correction
    adds to it. Alone, the same loose correction supports nothing: it cannot make a command."""
    first = Reading(0.7, -0.3, loose_parse(EXECUTE))
    wrong = Parse("u", ("set_parameters", ()), True, True, 0.4, 0.6, 3)
    second = Reading(0.3, -0.3, wrong, loose_parse(EXECUTE), 0.1)
    rule = dataclasses.replace(LOOSE, loose_moving_agreement=0.9)
    assert agree([first, second], rule).agreement == pytest.approx(1.0)
    assert agree([first, second], rule).act
    assert agree([second], rule).parse is None
    strict_correction = dataclasses.replace(second, corrected=loose_parse(EXECUTE, coverage=0.7))
    assert agree([strict_correction], rule).agreement == pytest.approx(0.3)
