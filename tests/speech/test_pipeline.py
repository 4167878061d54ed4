import numpy as np
import pytest

from apprentice.speech.agreement import AgreementRule
from apprentice.speech.pipeline import WHISPER_RULE, SpeechPipeline


@pytest.fixture(scope="module")
def pipeline():
    return SpeechPipeline(search="grammar")


def test_a_bare_stop_among_the_best_hypotheses_wins(pipeline):
    lists = (["slower", "go", "stop"], ["faster", "stop the robot"], ["glue the head", "stop"])
    for nbest in lists:
        _, final, _ = pipeline.post_process(nbest)
        assert pipeline._part("nlu").parse(final).intent == "stop", nbest


def test_a_path_that_stops_inside_the_grammar_is_not_a_stop_order(pipeline):
    # "stop the" is where the grammar search's lattice left "stop the learning" unfinished
    _, final, _ = pipeline.post_process(["start gluing", "stop the learning", "stop the"])
    assert pipeline._part("nlu").parse(final).intent != "stop"
    lm = SpeechPipeline(search="lm")
    _, final, _ = lm.post_process(["start gluing", "stop the learning", "stop the"])
    assert lm._part("nlu").parse(final).intent == "stop"  # a complete hypothesis there


def test_stop_inside_another_order_is_not_a_stop(pipeline):
    _, final, _ = pipeline.post_process(["start teaching", "stop teaching mode", "stop the glue"])
    assert pipeline._part("nlu").parse(final).intent != "stop"


def test_the_safety_rule_can_be_switched_off():
    plain = SpeechPipeline(search="grammar", safe_stop=False)
    _, final, _ = plain.post_process(["faster", "stop the robot"])
    assert plain._part("nlu").parse(final).intent != "stop"  # the corrector alone says "faster"


def test_an_enrolled_operator_gets_the_corrector_trained_on_enrolled_voices(tmp_path):
    speaker = tmp_path / "anna.mllr"
    assert SpeechPipeline()._corrector_name() == "whisper"  # the default recogniser
    assert SpeechPipeline(search="grammar")._corrector_name() == "grammar"
    assert SpeechPipeline(search="grammar", speaker=speaker)._corrector_name() == "grammar+mllr"
    assert SpeechPipeline(search="lm", speaker=speaker)._corrector_name() == "lm"
    assert SpeechPipeline(corrector="both")._corrector_name() == "both"
    assert SpeechPipeline(corrector="grammar+mllr")._part("corrector").table_


@pytest.fixture(scope="module")
def whisper():
    return SpeechPipeline(search="whisper")


def test_a_confident_list_is_acted_on_and_a_split_one_refused(whisper, pipeline):
    """Honest refusal: the frame's posterior over Whisper's n-best list decides; pocketsphinx's
    scores are no log-probabilities, so its 1-best carries all the mass."""
    agreed = ["glue the head", "glue the head please", "glue the bed"]
    _, final, _, confidence, refused = whisper.decide(agreed, [-1.0, -3.0, -6.0])
    assert final == "glue the head" and not refused and confidence > 0.8
    split = ["glue the head", "glue the body", "glue the outline"]
    _, final, _, confidence, refused = whisper.decide(split, [-1.0, -1.0, -1.0])
    assert refused and final == "" and confidence == pytest.approx(1 / 3, abs=0.01)
    assert not SpeechPipeline(search="whisper", refuse=False).decide(split, [-1.0] * 3)[4]
    _, final, _, confidence, refused = pipeline.decide(split, [-1.0, -1.0, -1.0])
    assert final == "glue the head" and confidence == 1.0 and not refused


#: tiny.en's list finds "glue the head" best, at about half the mass: alone, it asks again
UNSURE = (["glue the head", "glue the body", "glue the outline"], [-1.0, -1.5, -2.0])


def test_a_second_opinion_that_hears_the_same_command_settles_a_split_list(whisper):
    assert whisper.decide(*UNSURE)[4]
    same = (["glue the head", "glue the head please"], [-0.5, -3.0])
    _, final, _, confidence, refused = whisper.decide(*UNSURE, lambda: same)
    assert final == "glue the head" and not refused and confidence > 0.9
    other = (["glue the body", "glue the body please"], [-0.5, -3.0])
    assert whisper.decide(*UNSURE, lambda: other)[1:5:3] == ("", True)  # another command: ask
    assert whisper.decide(*UNSURE, lambda: ([], []))[4]  # the second heard nothing


def test_a_second_opinion_is_asked_only_when_the_first_list_cannot_decide(whisper):
    def never():
        raise AssertionError("the second model was asked")

    assert whisper.decide(["glue the head"], [-0.3], never)[1] == "glue the head"
    assert whisper.decide(["my cat likes fish"], [-0.5], never)[4]  # no frame to confirm
    assert whisper.decide(["stop", "slow"], [-1.0, -1.2], never)[1] == "stop"


def test_without_the_second_model_the_operator_is_asked_again(tmp_path, caplog):
    from apprentice.speech.whisper import WhisperRecogniser

    pipeline = SpeechPipeline(search="whisper")
    pipeline._parts["second"] = WhisperRecogniser(name="base", model=tmp_path)  # no model there
    tone = (0.1 * np.sin(2 * np.pi * 440 * np.arange(16000) / 16000)).astype(np.float32)
    second = pipeline._second_opinion_of(tone, 16000, asked := [])  # not silence: it loads
    with caplog.at_level("WARNING", logger="apprentice.speech.pipeline"):
        assert pipeline.decide(*UNSURE, second)[4]
    assert "no second opinion" in caplog.text and asked == []
    assert pipeline._parts["second"] is None  # not tried again on every utterance
    assert SpeechPipeline(search="whisper", second_opinion=None)._part("second") is None
    assert SpeechPipeline(search="whisper", whisper_model="base")._part("second") is None


def test_whisper_noise_heard_as_a_word_is_refused(whisper):
    """All hypotheses agree, but at -5.5 log-probability per word nothing was said."""
    _, final, _, confidence, refused = whisper.decide(["right", "right here"], [-11.0, -14.0])
    assert confidence > 0.9 and refused and final == ""


def test_what_the_nlu_rules_do_not_accept_is_refused(whisper):
    _, final, _, _, refused = whisper.decide(["my cat likes fish"], [-0.5])
    assert refused and final == ""


def test_a_stop_order_is_never_refused(pipeline):
    """A needless stop costs a restart; a missed one can hurt."""
    _, final, _, confidence, refused = pipeline.decide(["slower", "go", "stop"], [-1.0, -1.5, -4.0])
    assert pipeline._is_stop(final) and not refused and confidence < 0.5


def test_understanding_says_whether_it_was_refused(synth):
    """End to end with Whisper: what it cannot make out is refused, not guessed."""
    whisper = SpeechPipeline(search="whisper")
    rng = np.random.default_rng(3)
    noise = rng.standard_normal(32000).astype(np.float32) * 0.3
    result = whisper.understand(noise, 16000)
    assert result.refused or not result.recognition.heard
    assert result.text == "" and result.to_dict()["refused"] == result.refused


def test_a_sentence_with_a_word_the_domain_does_not_know_is_refused(whisper):
    """The NLU reads "seven purple dots" as seven-millimetre point glue, skipping "purple";
    "glue the bell" as gluing, skipping "bell"."""
    assert whisper.unknown_words("seven purple dots") == ["purple"]
    assert whisper.unknown_words("one millimetre or centimeter") == []  # units the NLU reads
    _, final, _, _, refused = whisper.decide(["seven purple dots"], [-0.5])
    assert refused and final == ""
    assert whisper.decide(["glue the bell"], [-0.5])[4]
    lenient = SpeechPipeline(search="whisper", refuse_unknown=False)
    assert lenient.decide(["glue the bell"], [-0.5])[1] == "glue the bell"


def test_phonetic_change_measures_how_unlike_the_hypotheses_a_sentence_is():
    change = SpeechPipeline.phonetic_change
    assert change(["glue the head"], "glue the head") == 0.0
    assert change(["glue the had", "glue the head"], "glue the head") == 0.0
    assert 0 < change(["glue the bed"], "glue the head") < 0.3
    assert change(["well it is hard enough to add anything"], "enough") > 0.6
    assert change([], "enough") == 1.0


def test_a_correction_that_sounds_like_nothing_heard_is_no_evidence(whisper):
    """ "glue the outline" heard as "really out line" (Flite at white 10 dB gave "really
    outline", which since session 9 reads as heard: the normaliser drops "really", and the
    outline alone is an answer): the corrector makes "glue outline" of it, a third of its
    sounds away from what Whisper heard: evidence under the shipped rule (at most half), none
    under a stricter one."""
    change = whisper.readings(["really out line"], [-1.0])[0].change
    assert 0.3 < change <= WHISPER_RULE.max_change
    assert whisper.decide(["really out line"], [-1.0])[1] == "glue outline"
    strict = SpeechPipeline(search="whisper", agreement=AgreementRule(max_change=0.3))
    assert strict.decide(["really out line"], [-1.0])[4]


def test_a_sentence_no_rule_reads_is_refused_not_rewritten_into_a_command(whisper):
    """The corrector cut "ears are cute" to make "the rabbit robot" (a switch of task) of a
    remark no rule reads (session 10's probes): a correction of such a sentence that drops or
    adds words, that is snapped onto a domain sentence, or that drops the "or" of a question,
    is no evidence, so the remark is refused. A mended mishearing still counts
    ("really out line", above, is two heard words made one)."""
    for remark in (
        "the rabbit ears are cute",
        "how old are you",  # "how are you", snapped
        "glue the head or the body",  # "glue the head the body": no longer a question
    ):
        assert whisper.readings([remark], [-1.0])[0].corrected is None
        _, final, _, confidence, refused = whisper.decide([remark], [-1.0])
        assert (final, confidence, refused) == ("", 0.0, True)


def test_a_right_hypothesis_is_kept_as_heard_not_rewritten(whisper):
    """Flite's "teach the outline again" (seeds 1 and 2, clean), which the corrector had turned
    into "the outline again" (a repeat, acted on): complete as heard, it is read as heard, and
    acted on when the list agrees (seed 2) or asked about when a third of it says "reach"
    (seed 1); never the repeat."""
    agreed = ["teach the outline again", "reach the outline again", "touch the outline again"]
    _, final, _, agreement, refused = whisper.decide(agreed, [-0.677, -3.545, -3.767])
    assert final == "teach the outline again" and not refused and agreement > 0.9
    split = ["teach the outline again", "reach the outline again", "watch the outline again",
             "touch the outline again"]  # fmt: skip
    _, final, _, agreement, refused = whisper.decide(split, [-1.434, -2.526, -3.3, -4.809])
    assert refused and final == "" and 0.6 < agreement < WHISPER_RULE.min_agreement
    heard = "okay so what i want you to do is glue the head"
    _, final, _, _, refused = whisper.decide([heard], [-0.468])
    assert final == "" and refused  # the rule covers 3 of its 10 words: a question, not a guess
    # ... but both stretches of "sorry could you repeat that" ask to hear it again
    assert whisper.decide(["sorry could you repeat that"], [-0.468])[1]


def test_a_frame_read_from_a_lone_slot_word_is_no_support(whisper):
    """Flite (seed 1, clean) said "load the learned model for the bear"; the two "let the
    learn(ed) model for the bear" hypotheses name only the bear, which the NLU reads as
    switching to it: they must not outvote the complete reading."""
    heard = ["load the learned model for the bear", "let the learn model for the bear",
             "let the learned model for the bear", "little and model for the bear"]  # fmt: skip
    scores = [-4.168, -4.585, -4.877, -4.648]
    readings = whisper.readings(heard, scores)
    assert [r.heard.coverage for r in readings[1:3]] == [0.0, 0.0]
    _, final, _, _, _ = SpeechPipeline(search="whisper", refuse=False).decide(heard, scores)
    assert whisper._part("nlu").parse(final).intent == "load_model"


@pytest.mark.slow
def test_flite_heard_by_both_whisper_models_is_acted_on_where_tiny_en_alone_asks_again():
    """Real audio: Flite's rms voice, clean. tiny.en's list does not agree enough on "carry on
    where you left off"; base, decoding the same samples, hears the same command."""
    from apprentice.speech.flite import FliteVoice
    from apprentice.speech.tts import Synthesiser
    from apprentice.speech.voices import speak

    samples = speak("carry on where you left off", FliteVoice("rms", 0.94), Synthesiser())
    samples = np.pad(samples, 4800)  # 0.3 s of room before and after, as the benchmark's
    alone = SpeechPipeline(search="whisper", second_opinion=None).understand(samples, 16000)
    assert alone.refused and alone.second_opinion is None
    both = SpeechPipeline(search="whisper").understand(samples, 16000)
    assert not both.refused and both.frame["intent"] == "resume"
    assert both.second_opinion is not None and both.to_dict()["second_opinion"]
