"""The echo canceller (speexdsp's adaptive filter through ctypes): it removes a known echo, keeps
the near end, and refuses what it cannot use."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis.extra.numpy import arrays

from apprentice.speech import echo
from apprentice.speech.echo import EchoCanceller

RATE, FRAME = 16000, 480


def _pcm(x: np.ndarray) -> np.ndarray:
    return np.round(np.clip(x, -1, 1) * 32767).astype(np.int16)


def _run(canceller: EchoCanceller, mic: np.ndarray, reference: np.ndarray) -> np.ndarray:
    return np.concatenate([canceller.cancel(mic[i : i + FRAME], reference[i : i + FRAME])
                           for i in range(0, mic.size, FRAME)])  # fmt: skip


def _similarity(out: np.ndarray, near: np.ndarray) -> float:
    """Correlation of the canceller's output with the near end it should keep (the output lags
    by the one frame of the residual-echo suppressor)."""
    return np.corrcoef(out[FRAME:].astype(float), near[:-FRAME].astype(float))[0, 1]


def _db(x: np.ndarray) -> float:
    return 10 * np.log10(np.mean(x.astype(np.float64) ** 2) + 1e-12)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def test_it_removes_a_delayed_filtered_echo(rng):
    n = 6 * RATE // FRAME * FRAME
    far = rng.standard_normal(n) * 0.1
    path = np.zeros(400)
    path[[40, 120, 390]] = [0.8, -0.3, 0.1]  # 2.5 ms delay and two reflections
    mic = np.convolve(far, path)[:n] + rng.standard_normal(n) * 1e-4
    out = _run(EchoCanceller(FRAME, RATE, tail_s=0.128), _pcm(mic), _pcm(far))
    last = slice(n - RATE, n)
    assert _db(_pcm(mic)[last]) - _db(out[last]) > 20  # echo return loss enhancement, dB


def test_it_keeps_the_near_end_when_the_robot_is_silent(rng):
    n = 2 * RATE // FRAME * FRAME
    near = _pcm(rng.standard_normal(n) * 0.05)
    out = _run(EchoCanceller(FRAME, RATE), near, np.zeros(n, np.int16))
    assert abs(_db(out) - _db(near)) < 1.0
    assert _similarity(out, near) > 0.97


def test_the_near_end_survives_double_talk(rng):
    n = 8 * RATE // FRAME * FRAME
    far = rng.standard_normal(n) * 0.1
    echo_ = np.concatenate([np.zeros(60), far])[:n] * 0.7
    near = np.zeros(n)
    near[6 * RATE :] = rng.standard_normal(n - 6 * RATE) * 0.05  # the operator joins in
    out = _run(EchoCanceller(FRAME, RATE, tail_s=0.128), _pcm(echo_ + near), _pcm(far))
    assert _similarity(out[6 * RATE :], near[6 * RATE :]) > 0.8


@settings(max_examples=25, deadline=None)
@given(arrays(np.int16, FRAME), arrays(np.int16, FRAME))
def test_a_frame_comes_back_a_frame(mic, reference):
    out = EchoCanceller(FRAME, RATE).cancel(mic, reference)
    assert out.dtype == np.int16 and out.shape == (FRAME,)


def test_silence_stays_silence():
    canceller = EchoCanceller(FRAME, RATE)
    zeros = np.zeros(FRAME, np.int16)
    assert not any(canceller.cancel(zeros, zeros).any() for _ in range(20))


@pytest.mark.parametrize("name, mic, reference", [
    ("microphone", np.zeros(FRAME, np.float32), np.zeros(FRAME, np.int16)),
    ("microphone", np.zeros(FRAME - 1, np.int16), np.zeros(FRAME, np.int16)),
    ("reference", np.zeros(FRAME, np.int16), np.zeros((FRAME, 2), np.int16)),
])  # fmt: skip
def test_a_wrong_frame_is_refused_by_name(name, mic, reference):
    with pytest.raises(ValueError, match=f"{name} must be int16 of shape \\({FRAME},\\)"):
        EchoCanceller(FRAME, RATE).cancel(mic, reference)


@pytest.mark.parametrize("kwargs", [{"frame": 0}, {"rate": -1}, {"tail_s": 0.0}])
def test_settings_must_be_positive(kwargs):
    settings_ = {"frame": FRAME, "rate": RATE, **kwargs}
    with pytest.raises(ValueError, match=f"{next(iter(kwargs))} must be positive"):
        EchoCanceller(**settings_)


def test_a_missing_library_says_what_to_install(monkeypatch):
    monkeypatch.setattr(echo, "_library", None)
    monkeypatch.setattr(echo.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(FileNotFoundError, match="apt-get install libspeexdsp1"):
        EchoCanceller(FRAME, RATE)


def test_close_frees_once():
    canceller = EchoCanceller(FRAME, RATE)
    freed = []
    library = canceller._lib

    class Counting:  # the real library, with its two destructors counted
        def __getattr__(self, name):
            function = getattr(library, name)
            if not name.endswith("_state_destroy"):
                return function
            return lambda state: (freed.append(name), function(state))[1]

    canceller._lib = Counting()
    canceller.close()
    canceller.close()  # a second close does nothing
    del canceller  # nor does the garbage collector after a close
    assert sorted(freed) == ["speex_echo_state_destroy", "speex_preprocess_state_destroy"]
