"""Speaker enrolment with the real sphinxtrain tools, synthesiser and recogniser."""

from __future__ import annotations

import argparse
import struct

import numpy as np
import pytest
from pocketsphinx import get_model_path

from apprentice.app.commands import enrol as enrol_cli
from apprentice.speech.asr import Recogniser
from apprentice.speech.domain import operator_sentences
from apprentice.speech.enrol import (
    MIN_RECORDINGS,
    EnrolmentError,
    enrol,
    prompts,
    read_sendump,
    write_mixture_weights,
)
from apprentice.speech.tts import Voice
from apprentice.speech.voices import TEST_VOICES

VOICE = Voice(TEST_VOICES[1], speed=165, pitch=45)


@pytest.fixture(scope="module")
def readings(synth):
    """Fourteen prompts read by a voice never used in training: (samples, rate, sentence)."""
    return [(*synth.synthesise(s, VOICE), s) for s in prompts(14)]


def _read_mllr(path) -> list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """Classes -> streams -> (A, b, variance scale) of a sphinxtrain MLLR file."""
    values = path.read_text().split()
    pos = 0

    def take(n):
        nonlocal pos
        out = np.array(values[pos : pos + n], dtype=float)
        pos += n
        return out

    n_classes, n_streams = (int(v) for v in take(2))
    classes = []
    for _ in range(n_classes):
        streams = []
        for _ in range(n_streams):
            d = int(take(1)[0])
            streams.append((take(d * d).reshape(d, d), take(d), take(d)))
        classes.append(streams)
    assert pos == len(values)
    return classes


def test_prompts_are_fixed_spoken_sentences_apart_from_the_operator_sentences():
    first = prompts()
    assert first == prompts() and len(first) == 30 and len(set(first)) == 30
    assert not set(first) & set(operator_sentences())
    assert all(len(s.split()) >= 4 and s == s.lower() for s in first)
    assert prompts(5) == first[:5]
    with pytest.raises(ValueError, match="positive int"):
        prompts(0)


def test_sendump_becomes_float_mixture_weights(tmp_path):
    weights = read_sendump(get_model_path("en-us/en-us") + "/sendump")
    assert weights.shape == (5126, 3, 128)
    assert np.all(weights > 0)
    np.testing.assert_allclose(weights.sum(axis=2), 1.0, rtol=1e-9)
    path = tmp_path / "mixture_weights"
    write_mixture_weights(weights, path)
    data = path.read_bytes()
    start = data.index(b"endhdr\n") + len(b"endhdr\n")
    assert start % 4 == 0
    assert struct.unpack_from("<I4i", data, start) == (0x11223344, 5126, 3, 128, weights.size)
    back = np.frombuffer(data, "<f4", offset=start + 20).reshape(weights.shape)
    np.testing.assert_allclose(back, weights, rtol=1e-6)


def test_enrolment_writes_a_transform_the_recogniser_applies(tmp_path, readings, synth):
    out = tmp_path / "speakers" / "operator.mllr"  # the folder is made
    done = enrol(readings, out)
    assert done.path == out and done.n_recordings == 14 and done.audio_s > 20
    (streams,) = _read_mllr(out)  # one class
    assert len(streams) == 3
    for a, b, scale in streams:
        assert a.shape == (13, 13) and np.all(np.isfinite(a)) and np.all(np.isfinite(b))
        assert 0.5 < np.mean(np.diag(a)) < 1.5  # near the identity: an adjustment, not a new model
        np.testing.assert_array_equal(scale, 1.0)  # means only
    adapted = Recogniser(mllr=out)
    samples, rate = synth.synthesise("glue the head", VOICE)
    assert adapted.recognise(samples, rate).text == "glue the head"


def test_a_reading_of_another_sentence_is_left_out(tmp_path, readings):
    wrong = list(readings)
    wrong[2] = (readings[5][0], readings[5][1], readings[2][2])
    done = enrol(wrong, tmp_path / "operator.mllr")
    assert 3 in done.rejected


def test_bad_enrolments_say_why_and_keep_the_old_transform(tmp_path, readings):
    out = tmp_path / "operator.mllr"
    out.write_text("the operator's good transform")
    with pytest.raises(EnrolmentError, match=f"at least {MIN_RECORDINGS} recordings, got 3"):
        enrol(readings[:3], out)
    with pytest.raises(EnrolmentError, match="recording 2: the sentence must be lower-case"):
        enrol([readings[0], (readings[1][0], readings[1][1], "Glue the HEAD!"), *readings[2:]],
              out)  # fmt: skip
    silent = (np.zeros(22050, np.float32), 22050, readings[4][2])
    with pytest.raises(EnrolmentError, match=r"recording 5 .* silent"):
        enrol([*readings[:4], silent, *readings[5:]], out)
    assert out.read_text() == "the operator's good transform"


def test_a_missing_tool_names_its_package(tmp_path, readings, monkeypatch):
    import apprentice.speech.enrol as module

    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(module, "SPHINXTRAIN_DIR", tmp_path)
    with pytest.raises(EnrolmentError, match="apt-get install sphinx"):
        enrol(readings, tmp_path / "operator.mllr")


def test_recogniser_refuses_a_missing_transform(tmp_path):
    with pytest.raises(FileNotFoundError, match="apprentice enrol"):
        Recogniser(mllr=tmp_path / "nobody.mllr")


def _run_cli(argv):
    parser = argparse.ArgumentParser()
    enrol_cli.add_arguments(parser)
    return enrol_cli.run(parser.parse_args(argv))


def test_enrol_command_from_prompts_to_transform(tmp_path, capsys):
    folder = tmp_path / "anna"
    assert _run_cli([str(folder), "--write-prompts", "-n", "12"]) == 0
    lines = (folder / "prompts.txt").read_text().splitlines()
    assert lines[0] == f"01\t{prompts(1)[0]}" and len(lines) == 12
    assert _run_cli([str(folder)]) == 2 and "-o FILE.mllr is needed" in capsys.readouterr().err
    out = tmp_path / "anna.mllr"
    assert _run_cli([str(folder), "-o", str(out), "--speak", VOICE.name]) == 0
    assert (folder / "07.wav").exists() and out.exists()
    assert "speaker transform from" in capsys.readouterr().out
    (folder / "prompts.txt").write_text("01\tglue the head\nthis line has no number\n")
    assert _run_cli([str(folder), "-o", str(out)]) == 2
    assert "line 2: expected 'NN<TAB>sentence'" in capsys.readouterr().err


def test_dictionary_has_every_pronunciation_or_names_the_word(models):
    from apprentice.speech.enrol import dictionary

    entries = dictionary(["read the record"], models).splitlines()
    assert "read R EH D" in entries and "read(2) R IY D" in entries  # the CMU alternatives
    with pytest.raises(EnrolmentError, match="no pronunciation for 'zzgrox'"):
        dictionary(["glue the zzgrox"], models)


def test_data_sets_decode_enrolled_searches_from_the_same_audio(tmp_path, readings):
    from apprentice.speech.dataset import Item, record
    from apprentice.speech.voices import Speaker

    transform = enrol(readings, tmp_path / "operator.mllr").path
    items = [Item("glue the head", Speaker(VOICE, 25.0, -3.0), "operator")]
    (rec,) = record(items, ("grammar", "grammar+mllr"), progress=False,
                    transforms={VOICE.name: transform})  # fmt: skip
    assert set(rec["searches"]) == {"grammar", "grammar+mllr"}
    assert rec["searches"]["grammar+mllr"]["nbest"][0][0] == "glue the head"
    with pytest.raises(ValueError, match=r"speaker transform for \['en-gb\+m3'\]"):
        next(record(items, ("grammar+mllr",), progress=False))
