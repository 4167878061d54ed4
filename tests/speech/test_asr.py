"""The real recogniser on real synthesised speech: n-best lists, streams, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from apprentice.speech import audio
from apprentice.speech.asr import NOTHING_HEARD, Hypothesis, Recogniser, merge_nbest
from apprentice.speech.tts import Voice
from apprentice.speech.voices import Speaker, render


@pytest.fixture(scope="module")
def glue_head(synth):
    """'glue the head' by an unseen voice in a room with a noise floor, 16 kHz mono."""
    speaker = Speaker(Voice("en-us+f2", speed=160), snr_db=25.0, gain_db=-3.0)
    return render("glue the head", speaker, synth, np.random.default_rng(0))


def test_grammar_recognises_a_command(recogniser, glue_head):
    result = recogniser.recognise(glue_head, 16000)
    assert result.text == "glue the head"
    assert result.heard and result.message == ""
    assert 1 <= len(result.nbest) <= 10
    assert len({h.text for h in result.nbest}) == len(result.nbest)
    assert result.levels.duration_s == pytest.approx(glue_head.size / 16000)
    assert result.to_dict()["nbest"][0]["text"] == "glue the head"


def test_grammar_sentences_come_before_partial_paths(recogniser, models, synth):
    # a short command: pocketsphinx's grammar n-best list then holds paths that stop inside
    # the grammar, which must come after every sentence the grammar accepts
    speaker = Speaker(Voice("en-gb+m3", speed=180), snr_db=20.0, gain_db=-3.0)
    help_me = render("help", speaker, synth, np.random.default_rng(1))
    nbest = [h.text for h in recogniser.recognise(help_me, 16000).nbest]
    accepted = set(models.sentences("grammar"))
    flags = [h in accepted for h in nbest]
    assert any(flags) and not all(flags), nbest
    assert flags == sorted(flags, reverse=True), nbest


def test_language_model_search(recogniser, glue_head):
    result = recogniser.recognise(glue_head, 16000, search="lm")
    assert result.search == "lm"
    assert result.text == "glue the head"
    assert len(result.nbest) > 1


def test_both_searches_merge(recogniser, glue_head):
    result = recogniser.recognise(glue_head, 16000, search="both")
    assert result.text == "glue the head"
    assert len(result.nbest) > 1


def test_file_at_another_rate_and_stereo_is_converted(recogniser, glue_head, tmp_path):
    from scipy.signal import resample_poly

    x44 = resample_poly(glue_head, 441, 160)
    sf.write(tmp_path / "stereo44k.wav", np.stack([x44, x44], axis=1), 44100)
    assert recogniser.recognise_file(tmp_path / "stereo44k.wav").text == "glue the head"


def test_strict_recogniser_refuses_wrong_rate(models, glue_head):
    strict = Recogniser(models, strict=True)
    with pytest.raises(ValueError, match="22050 Hz; the recogniser needs 16000"):
        strict.recognise(np.zeros(22050, np.float32), 22050)


def test_stream_of_chunks(recogniser, glue_head):
    # the running cepstral mean adapts during the first utterance of a live session
    for _ in range(2):
        stream = recogniser.stream()
        for start in range(0, glue_head.size, 1024):
            stream.feed((glue_head[start : start + 1024] * 32767).astype(np.int16))
        result = stream.finish()
    assert result.text == "glue the head"
    with pytest.raises(RuntimeError, match="finished"):
        stream.feed(glue_head[:100])


def test_stream_refuses_stereo_chunks(recogniser):
    stream = recogniser.stream()
    with pytest.raises(ValueError, match="mono"):
        stream.feed(np.zeros((100, 2), np.float32))
    stream.finish()


@pytest.mark.parametrize("samples", [np.zeros(0), np.zeros(32000), np.full(800, 0.3)])
def test_silence_and_empty_audio_are_not_heard(recogniser, samples):
    result = recogniser.recognise(samples.astype(np.float32), 16000)
    assert not result.heard and result.text == ""
    assert result.message == NOTHING_HEARD


def test_quiet_room_noise_is_not_heard(recogniser):
    noise = audio.dither(np.zeros(32000, np.float32), -58.0, np.random.default_rng(1))
    assert recogniser.recognise(noise, 16000).message == NOTHING_HEARD


def test_clipped_audio_is_flagged_and_still_recognised(recogniser, glue_head):
    clipped = np.clip(glue_head * 8, -1, 1)  # 5 % of the samples at full scale
    result = recogniser.recognise(clipped, 16000)
    assert result.levels.clipped
    assert "clipped" in result.message
    assert result.text == "glue the head"


def test_recordings_do_not_depend_on_history(models, recogniser, glue_head):
    fresh = Recogniser(models).recognise(glue_head, 16000)
    assert recogniser.recognise(glue_head, 16000).nbest == fresh.nbest


def test_bad_arguments(models):
    with pytest.raises(ValueError, match="search"):
        Recogniser(models, search="nope")
    with pytest.raises(ValueError, match="n_best"):
        Recogniser(models, n_best=0)


def test_merge_nbest():
    a = (Hypothesis("a", -1), Hypothesis("b", -2))
    b = (Hypothesis("b", -1), Hypothesis("c", -3))
    assert [h.text for h in merge_nbest(a, b, n=10)] == ["a", "b", "c"]
    assert [h.text for h in merge_nbest(a, b, n=2)] == ["a", "b"]
