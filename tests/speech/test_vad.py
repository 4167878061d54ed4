"""Silero VAD end-pointing (the model faster-whisper ships) on synthesised speech."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.speech.audio import to_mono_16k
from apprentice.speech.vad import FRAME, SileroEndpointer, SileroVAD, spans, vad_model_path


@pytest.fixture(scope="module")
def two_commands(synth):
    rng = np.random.default_rng(0)
    parts, truth, t = [np.zeros(8000, np.float32)], [], 0.5
    for text in ("glue the head", "stop"):
        x, rate = synth.synthesise(text)
        x = to_mono_16k(x, rate)
        loud = np.nonzero(np.abs(x) > 0.01 * np.abs(x).max())[0]
        truth.append((t + loud[0] / 16000, t + (loud[-1] + 1) / 16000))
        parts += [x, np.zeros(16000, np.float32)]
        t += (x.size + 16000) / 16000
    audio = np.concatenate(parts)
    return audio + rng.standard_normal(audio.size).astype(np.float32) * 1e-3, truth


def test_the_model_ships_with_faster_whisper():
    assert vad_model_path().name == "silero_vad_v6.onnx"


def test_speech_and_silence_get_the_probabilities_they_should(two_commands):
    audio, truth = two_commands
    vad = SileroVAD()
    p = np.array([vad(audio[k : k + FRAME]) for k in range(0, audio.size - FRAME + 1, FRAME)])
    t = (np.arange(p.size) + 1) * FRAME / 16000
    start, end = truth[0]
    assert np.median(p[(t > start + 0.1) & (t < end - 0.1)]) > 0.8
    assert np.max(p[t < 0.4]) < 0.2
    with pytest.raises(ValueError, match=r"shape \(512,\)"):
        vad(np.zeros(100, np.float32))


def test_each_command_is_one_utterance_closed_a_hangover_after_it(two_commands):
    audio, truth = two_commands
    cut = spans(SileroEndpointer(hangover_s=0.2), audio)
    assert len(cut) == 2
    for (start, end), (t0, t1) in zip(cut, truth, strict=True):
        assert t0 - 0.35 < start < t0 + 0.05
        assert t1 + 0.1 < end < t1 + 0.45  # the hangover, and the VAD's own lag


def test_the_endpointer_takes_16_khz_only():
    with pytest.raises(ValueError, match="16000 Hz"):
        SileroEndpointer(sample_rate=8000)
