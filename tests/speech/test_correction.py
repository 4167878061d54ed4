"""The corrector and the snapper, on examples whose right answers are known."""

from __future__ import annotations

import pytest

from apprentice.speech.correction import (
    Corrector,
    content_words,
    phrase_pairs,
    phrases_sound_alike,
)
from apprentice.speech.ngram import WittenBellLM
from apprentice.speech.snap import Snapper

DOMAIN = ["glue the head", "glue the body", "glue the outline", "stop", "use point glue",
          "start teaching mode", "stop teaching"]  # fmt: skip


@pytest.fixture(scope="module")
def lm():
    return WittenBellLM(3).fit(s.split() for s in DOMAIN)


def _examples():
    """A recogniser that hears 'head' as 'had' and drops 'mode', and is otherwise right."""
    out = []
    for _ in range(5):
        out += [
            (["glue the had", "glue the head"], "glue the head"),
            (["glue the body"], "glue the body"),
            (["start teaching"], "start teaching mode"),
            (["use point glue"], "use point glue"),
            (["stop"], "stop"),
            (["stop teaching"], "stop teaching"),
            (["glue the outline"], "glue the outline"),
        ]
    return out


def test_phrase_pairs_follow_the_alignment():
    pairs = set(phrase_pairs("glue the had".split(), "glue the head".split(), max_phrase=2))
    assert (("had",), ("head",)) in pairs
    assert (("the", "had"), ("the", "head")) in pairs
    assert (("glue",), ("glue",)) in pairs
    # a deleted reference word travels with a neighbouring hypothesis word
    pairs = set(phrase_pairs("start teaching".split(), "start teaching mode".split()))
    assert (("teaching",), ("teaching", "mode")) in pairs


def test_corrector_learns_the_recognisers_errors(lm):
    corrector = Corrector().fit(_examples(), lm)
    assert corrector.correct(["glue the had"]).text == "glue the head"
    assert corrector.correct(["start teaching"]).text == "start teaching mode"
    assert corrector.correct(["glue the body"]).text == "glue the body"
    assert corrector.correct(["stop teaching"]).text == "stop teaching"


def test_corrector_uses_phonetics_for_unseen_words(lm):
    corrector = Corrector().fit(_examples(), lm)
    # "outlyne" was never seen; its metaphone code matches "outline"
    assert corrector.correct(["glue the outlyne"]).text == "glue the outline"


def test_corrector_round_trip(lm, tmp_path):
    corrector = Corrector().fit(_examples(), lm)
    corrector.save(tmp_path / "c.json")
    again = Corrector.load(tmp_path / "c.json")
    assert again.weights == corrector.weights
    assert again.learn_nbest == corrector.learn_nbest
    for nbest, _ in _examples()[:7]:
        assert again.correct(nbest) == corrector.correct(nbest)


def test_counting_only_the_best_entries_keeps_phrases_apart(lm):
    # "stop" and "stop teaching" are each other's runner-up: counted from every entry, each
    # looks like a mishearing of the other
    examples = [(["stop", "stop teaching"], "stop"), (["stop teaching", "stop"], "stop teaching")]
    examples *= 5
    deep = Corrector(learn_nbest=2).fit(examples, lm, tune=False)
    shallow = Corrector(learn_nbest=1).fit(examples, lm, tune=False)
    assert set(deep.counts_[("stop",)]) == {("stop",), ("stop", "teaching")}
    assert shallow.counts_[("stop",)] == {("stop",): 10}  # also inside "stop teaching"
    assert shallow.correct(["stop"]).text == "stop"


def test_tuning_holds_out_whole_voices(lm):
    examples = _examples()
    voices = [f"voice{k % 10}" for k in range(len(examples))]
    held = Corrector()._held_out(len(examples), voices)
    held_voices = {voices[i] for i in held}
    assert len(held_voices) == 2  # a fifth of the ten voices
    assert held == {i for i, v in enumerate(voices) if v in held_voices}
    corrector = Corrector().fit(examples, lm, groups=voices)
    assert corrector.correct(["glue the had"]).text == "glue the head"
    with pytest.raises(ValueError, match="one label per example: 3 labels, 35 examples"):
        Corrector().fit(examples, lm, groups=voices[:3])


def test_corrector_needs_examples(lm):
    with pytest.raises(ValueError, match="at least one"):
        Corrector().fit([], lm)


def test_snapper():
    snapper = Snapper(DOMAIN, max_distance=0.34)
    assert snapper.snap("glue the head").snapped is False
    s = snapper.snap("glue a head")
    assert s.snapped and s.text == "glue the head" and s.distance == pytest.approx(1 / 3)
    far = snapper.snap("what is the weather like")
    assert not far.snapped and far.text == "what is the weather like"
    assert snapper.snap("").text == ""


def test_snapper_leaves_accepted_sentences_alone():
    snapper = Snapper(DOMAIN, accepts=lambda t: t.startswith("glue"))
    assert snapper.snap("glue the bear").text == "glue the bear"
    assert snapper.snap("start teachin mode").text == "start teaching mode"


def test_snapper_arguments():
    with pytest.raises(ValueError, match="at least one"):
        Snapper([])
    with pytest.raises(ValueError, match="max_distance"):
        Snapper(DOMAIN, max_distance=2.0)


def _dropping_examples():
    """A few training voices whose recogniser lost "the head" and "twenty" now and then."""
    out = []
    for _ in range(6):
        out += [
            (["glue"], "glue the head"),
            (["teach the head"], "the head"),
            (["twenty five"], "five"),
            (["glue the had"], "glue the head"),
        ]
    return out + [(["glue the head"], "glue the head"), (["five"], "five")]


def test_a_protected_corrector_keeps_content_words_without_acoustic_evidence(lm):
    """Learned deletions and swaps of content words are dropped, phonetic mends are kept."""
    free = Corrector().fit(_dropping_examples(), lm, tune=False)
    assert free.correct(["teach the head"]).text == "the head"  # what the statistics say
    kept = Corrector(protected=content_words()).fit(_dropping_examples(), lm, tune=False)
    assert kept.correct(["teach the head"]).text == "teach the head"
    assert kept.correct(["twenty five"]).text == "twenty five"
    assert kept.correct(["glue the had"]).text == "glue the head"  # "had" sounds like "head"
    assert kept.keeps_content(("really", "glue"), ("glue",))  # a filler may go
    assert not kept.keeps_content(("glue", "the", "man"), ("glue",))  # other words may not


def test_protected_words_survive_saving(lm, tmp_path):
    kept = Corrector(protected=frozenset({"glue", "head"})).fit(_examples(), lm, tune=False)
    kept.save(tmp_path / "c.json")
    assert Corrector.load(tmp_path / "c.json").protected == frozenset({"glue", "head"})


@pytest.mark.parametrize(
    ("a", "b", "alike"),
    [("work these", "workpiece", True), ("to", "two", True), ("bare", "bear", True),
     ("seventeen", "seventy", True), ("twenty five", "twenty", False),
     ("teach the", "the", False), ("start now", "stop", False), ("put glue on", "but", False)],
)  # fmt: skip
def test_phrases_sound_alike(a, b, alike):
    assert phrases_sound_alike(a.split(), b.split()) is alike
    assert phrases_sound_alike(b.split(), a.split()) is alike  # symmetric


def test_content_words_come_from_the_lexicon():
    words = content_words()
    assert {"twenty", "five", "bear", "head", "workpiece", "point", "glue", "teach"} <= words
    assert not {"the", "please", "it"} & words
