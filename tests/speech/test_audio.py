"""The recogniser's front end: rates, channels, levels, dither."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf
from hypothesis import given
from hypothesis import strategies as st

from apprentice.speech import audio


@given(rate=st.sampled_from([8000, 11025, 22050, 44100, 48000]), n=st.integers(100, 5000))
def test_resampling_keeps_duration(rate, n):
    out = audio.to_mono_16k(np.zeros(n, np.float32), rate)
    assert abs(out.size - n * 16000 / rate) <= 1


def test_resampling_keeps_a_tone():
    t = np.arange(44100) / 44100
    out = audio.to_mono_16k(np.sin(2 * np.pi * 440 * t).astype(np.float32), 44100)
    spectrum = np.abs(np.fft.rfft(out))
    assert abs(np.argmax(spectrum) * 16000 / out.size - 440) < 2


def test_channels_are_mixed_down():
    stereo = np.stack([np.full(1600, 0.5), np.full(1600, -0.1)], axis=1)
    np.testing.assert_allclose(audio.to_mono_16k(stereo, 16000), 0.2, atol=1e-6)


def test_strict_refuses_rate_and_channels():
    with pytest.raises(ValueError, match="44100 Hz; the recogniser needs 16000"):
        audio.to_mono_16k(np.zeros(100), 44100, strict=True)
    with pytest.raises(ValueError, match="2 channels"):
        audio.to_mono_16k(np.zeros((100, 2)), 16000, strict=True)


def test_unusable_rate_and_shape():
    with pytest.raises(ValueError, match="below 8000 Hz"):
        audio.to_mono_16k(np.zeros(100), 4000)
    with pytest.raises(ValueError, match="rate"):
        audio.to_mono_16k(np.zeros(100), 0)
    with pytest.raises(ValueError, match="shape"):
        audio.to_mono_16k(np.zeros((2, 2, 2)), 16000)


def test_int16_input_is_scaled():
    out = audio.to_mono_16k(np.full(10, -16384, np.int16), 16000)
    np.testing.assert_allclose(out, -0.5)


def test_levels_silence_and_clipping():
    assert audio.levels(np.zeros(0)).silent
    assert audio.levels(np.zeros(16000)).silent
    assert audio.levels(np.full(1000, 0.5)).silent  # 1000 samples = 62 ms: too short
    loud = audio.levels(np.clip(3 * np.sin(np.arange(16000) / 5.0), -1, 1))
    assert not loud.silent and loud.clipped and loud.peak == pytest.approx(1.0)


@given(level=st.floats(-80, -30))
def test_dither_level(level):
    rng = np.random.default_rng(0)
    noise = audio.dither(np.zeros(20000, np.float32), level, rng)
    assert audio.levels(noise).rms_dbfs == pytest.approx(level, abs=0.3)


def test_no_dither_is_identity():
    x = np.linspace(-1, 1, 50, dtype=np.float32)
    np.testing.assert_array_equal(audio.dither(x, None, np.random.default_rng(0)), x)


def test_pcm16_saturates():
    pcm = np.frombuffer(audio.to_pcm16(np.array([-2.0, 0.0, 2.0])), "<i2")
    assert pcm.tolist() == [-32768, 0, 32767]


def test_read_wav_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        audio.read_wav(tmp_path / "missing.wav")
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"not a wav file at all")
    with pytest.raises(ValueError, match="not a readable audio file"):
        audio.read_wav(bad)


def test_read_wav_2d(tmp_path):
    sf.write(tmp_path / "s.wav", np.zeros((800, 2)), 8000)
    samples, rate = audio.read_wav(tmp_path / "s.wav")
    assert samples.shape == (800, 2) and rate == 8000
