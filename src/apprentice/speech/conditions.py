"""Acoustic conditions of the benchmark: additive white or babble noise at a set SNR, and a
reverberant room (sox's ``reverb`` effect).

The SNR is measured against the level of the *voiced* samples (above 1e-4), as
:func:`apprentice.speech.voices.render` does, so 10 dB means the noise's RMS is 10 dB under the
speech's while it is speaking.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from functools import cache

import numpy as np

#: The benchmark's conditions, in the order of its tables.
CONDITIONS = ("clean", "white 20 dB", "white 10 dB", "babble 20 dB", "babble 10 dB", "reverb")
#: sox ``reverb`` settings of the room: reverberance 60 %, HF damping 50 %, room scale 80 %,
#: stereo depth 100 %, pre-delay 15 ms (a medium room with hard walls; RT60 about 0.5 s).
REVERB = ("60", "50", "80", "100", "15")
#: The talkers of babble noise: espeak-ng *training* voices (every third of
#: :data:`apprentice.speech.voices.TRAIN_VOICES`, tested), never a held-apart one.
BABBLE_VOICES = (
    "en-us+m1",
    "en-gb+m2",
    "en-029+f4",
    "en-us+Mike",
    "en-gb-x-rp+m8",
    "en-gb-scotland+f5",
)
#: Talkers mixed into babble noise.
BABBLE_TALKERS = len(BABBLE_VOICES)


@dataclass(frozen=True)
class Condition:
    """One acoustic condition: ``noise`` ("none", "white" or "babble") at ``snr_db``, and
    whether the speech is played in the reverberant room first."""

    noise: str = "none"
    snr_db: float = float("inf")
    reverb: bool = False

    @classmethod
    def parse(cls, name: str) -> Condition:
        """``"clean"``, ``"white 20 dB"``, ``"babble 10 dB"`` or ``"reverb"``."""
        if name == "clean":
            return cls()
        if name == "reverb":
            return cls(reverb=True)
        parts = name.split()
        if len(parts) == 3 and parts[0] in ("white", "babble") and parts[2] == "dB":
            return cls(parts[0], float(parts[1]))
        raise ValueError(f"unknown condition {name!r}: one of {', '.join(CONDITIONS)}")


def voiced_rms(x: np.ndarray) -> float:
    """RMS of the samples above 1e-4 in magnitude (1e-3 if there are none)."""
    voiced = x[np.abs(x) > 1e-4]
    return float(np.sqrt(np.mean(voiced**2))) if voiced.size else 1e-3


def add_noise(x: np.ndarray, noise: np.ndarray, snr_db: float) -> np.ndarray:
    """``x`` plus ``noise`` (same shape) scaled to ``snr_db`` below ``x``'s voiced level."""
    scale = voiced_rms(x) / max(float(np.sqrt(np.mean(noise**2))), 1e-12) * 10 ** (-snr_db / 20)
    return (x + scale * noise).astype(np.float32)


def reverberate(x: np.ndarray, rate: int = 16000) -> np.ndarray:
    """``x`` (float32, shape (n,)) played in the room of :data:`REVERB`, by sox; the output is
    longer by the reverberation tail (0.5 s) and has the input's voiced level."""
    sox = shutil.which("sox")
    if sox is None:
        raise RuntimeError("sox not found: install it with 'apt-get install sox'")
    fmt = ["-t", "f32", "-r", str(rate), "-c", "1"]
    tail = np.concatenate([x, np.zeros(rate // 2, np.float32)]).astype("<f4")
    proc = subprocess.run([sox, *fmt, "-", *fmt, "-", "reverb", *REVERB, "channels", "1"],
                          input=tail.tobytes(), capture_output=True, check=True,
                          timeout=30)  # fmt: skip
    y = np.frombuffer(proc.stdout, dtype="<f4").astype(np.float32)
    return y * (voiced_rms(x) / voiced_rms(y))


@cache
def babble_track(seconds: float = 30.0, seed: int = 0) -> np.ndarray:
    """Babble: :data:`BABBLE_TALKERS` of the :data:`BABBLE_VOICES` reading domain sentences at
    once, shape (seconds * 16000,), unit RMS. (Never a voice of the held-apart family.)"""
    from apprentice.speech import audio
    from apprentice.speech.domain import variant_sentences
    from apprentice.speech.tts import Synthesiser, Voice

    rng = np.random.default_rng(seed)
    n = int(seconds * audio.TARGET_RATE)
    synth, track = Synthesiser(), np.zeros(n, np.float32)
    sentences = variant_sentences(12 * BABBLE_TALKERS, seed + 77)
    for k in range(BABBLE_TALKERS):
        voice = Voice(BABBLE_VOICES[k], speed=170)
        talk = []
        for s in sentences[k::BABBLE_TALKERS]:
            x, rate = synth.synthesise(s, voice)
            talk.append(audio.to_mono_16k(x, rate))
        talker = np.tile(np.concatenate(talk), 3)
        start = int(rng.integers(0, talker.size - n)) if talker.size > n else 0
        talker = talker[start : start + n]
        track[: talker.size] += talker / voiced_rms(talker)
    return track / float(np.sqrt(np.mean(track**2)))


def apply(x: np.ndarray, condition: Condition, rng: np.random.Generator) -> np.ndarray:
    """``x`` (16 kHz mono float32) in ``condition``; the noise drawn from ``rng``."""
    y = reverberate(x) if condition.reverb else x.astype(np.float32)
    if condition.noise == "white":
        y = add_noise(y, rng.standard_normal(y.size).astype(np.float32), condition.snr_db)
    elif condition.noise == "babble":
        track = babble_track()
        start = int(rng.integers(0, track.size - y.size)) if track.size > y.size else 0
        noise = np.resize(track[start:], y.size)
        y = add_noise(y, noise, condition.snr_db)
    return np.clip(y, -1.0, 1.0).astype(np.float32)
