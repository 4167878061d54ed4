"""Domain models: n-gram model, JSGF writer, pronunciations, alignment."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pocketsphinx import Config, Jsgf, LogMath, NGramModel
from rapidfuzz.distance import Levenshtein

from apprentice.speech.align import align, word_error_rate, word_errors
from apprentice.speech.g2p import espeak_pronunciation, ipa_to_arpabet, out_of_vocabulary
from apprentice.speech.jsgf import sentences_to_jsgf
from apprentice.speech.ngram import WittenBellLM

WORDS = st.sampled_from(["glue", "the", "head", "body", "stop", "use", "point", "mode", "no"])
SENTENCES = st.lists(st.lists(WORDS, min_size=1, max_size=6), min_size=1, max_size=12)


@given(SENTENCES, st.lists(WORDS, max_size=3))
def test_witten_bell_is_a_distribution(sentences, context):
    lm = WittenBellLM(3).fit(sentences)
    vocab = sorted(lm.vocabulary_) + ["<unk>"]
    assert sum(lm.prob(w, ["<s>", *context]) for w in vocab) == pytest.approx(1.0)


def test_witten_bell_prefers_seen_sentences():
    lm = WittenBellLM(3).fit([s.split() for s in ["glue the head", "glue the body", "stop"]])
    seen, scrambled = "glue the head".split(), "head the glue".split()
    assert lm.sentence_logprob(seen) > lm.sentence_logprob(scrambled)
    assert lm.prob("zebra", ["glue"]) > 0


def test_arpa_loads_in_pocketsphinx_and_agrees(tmp_path):
    lm = WittenBellLM(3).fit([s.split() for s in ["glue the head", "glue the body", "stop now"]])
    lm.write_arpa(tmp_path / "lm.arpa")
    ps = NGramModel(Config(), LogMath(), str(tmp_path / "lm.arpa"))
    assert ps.size() == 3
    # pocketsphinx reads back the same probabilities (its prob() takes the word, then the history)
    for word, history in (("head", ["glue", "the"]), ("now", ["stop"]), ("body", ["glue"])):
        expected = math.log(lm.prob(word, history))
        assert ps.prob([word, *reversed(history)]) * math.log(1.0001) == pytest.approx(
            expected, abs=1e-3
        )
    lm2 = WittenBellLM.from_dict(lm.to_dict())
    assert lm2.prob("head", ["glue", "the"]) == lm.prob("head", ["glue", "the"])


def test_language_model_errors():
    with pytest.raises(ValueError, match="no sentences"):
        WittenBellLM(3).fit([])
    with pytest.raises(ValueError, match="order"):
        WittenBellLM(0).fit([["a"]])
    with pytest.raises(ValueError, match="boundary"):
        WittenBellLM(2).fit([["a", "</s>"]])


@given(sentences=SENTENCES)
def test_jsgf_accepts_exactly_the_sentences(sentences, tmp_path_factory):
    path = tmp_path_factory.mktemp("g") / "g.jsgf"
    path.write_text(sentences_to_jsgf(sentences))
    jsgf = Jsgf(str(path))
    fsg = jsgf.build_fsg(jsgf.get_rule("domain.command"), LogMath(), 7.5)
    for s in sentences:
        assert fsg.accept(" ".join(s))
    known = {tuple(s) for s in sentences}
    for s in sentences:
        longer = (*s, "glue")
        if longer not in known:
            assert not fsg.accept(" ".join(longer))


def test_jsgf_errors():
    with pytest.raises(ValueError, match="at least one"):
        sentences_to_jsgf([[]])
    with pytest.raises(ValueError, match="letters"):
        sentences_to_jsgf([["glue", "20"]])


def test_ipa_to_arpabet():
    assert ipa_to_arpabet("wˈɜːkpiːs") == "W ER K P IY S"
    assert ipa_to_arpabet("tʃˈɜːtʃ") == "CH ER CH"
    with pytest.raises(ValueError, match="no ARPAbet"):
        ipa_to_arpabet("ʀ")


def test_espeak_fills_the_dictionary_gaps():
    assert espeak_pronunciation("workpiece") == "W ER K P IY S"
    oov = out_of_vocabulary(["glue", "workpiece", "iiwa"])
    assert set(oov) == {"workpiece", "iiwa"}
    with pytest.raises(ValueError, match="lower-case"):
        espeak_pronunciation("Glue!")


@given(st.lists(WORDS, max_size=8), st.lists(WORDS, max_size=8))
def test_alignment_is_a_minimal_edit_script(hyp, ref):
    cols = align(hyp, ref)
    assert [h for h, _ in cols if h is not None] == hyp
    assert [r for _, r in cols if r is not None] == ref
    assert word_errors(hyp, ref) == Levenshtein.distance(hyp, ref)


def test_word_error_rate():
    pairs = [("glue the had".split(), "glue the head".split()), (["stop"], ["stop"])]
    assert word_error_rate(pairs) == pytest.approx(1 / 4)
    with pytest.raises(ValueError):
        word_error_rate([([], [])])
    assert math.isclose(word_error_rate([(["a", "b"], [])] + [(["x"], ["x"])]), 2.0)


def test_stale_shipped_models_are_rebuilt_in_the_per_user_directory(tmp_path, monkeypatch):
    import shutil

    from apprentice.speech import domain

    shipped = tmp_path / "data"
    shutil.copytree(domain.DATA_DIR / "models", shipped / "models")
    manifest = shipped / "models" / "manifest.json"
    manifest.write_text(manifest.read_text().replace('"fingerprint": "', '"fingerprint": "old'))
    before = {p.name: p.read_bytes() for p in (shipped / "models").iterdir()}
    monkeypatch.setattr(domain, "DATA_DIR", shipped)
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    models = domain.DomainModels.default()
    assert models.directory == tmp_path / "home" / "speech-models" and models.is_fresh()
    assert {p.name: p.read_bytes() for p in (shipped / "models").iterdir()} == before
    assert models.sentences() == domain.DomainModels(domain.DATA_DIR / "models").sentences()
