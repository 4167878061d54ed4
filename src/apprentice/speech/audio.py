"""The recogniser's audio front end: 16 kHz mono, level checks and a dither.

pocketsphinx's acoustic model expects 16 kHz mono 16-bit audio. Files at other rates are
resampled (polyphase, :func:`scipy.signal.resample_poly`) unless ``strict`` asks to refuse them;
several channels are averaged. Digital silence (runs of exact zeros, as synthesised speech and
some sound cards produce) makes the feature extraction's log energies degenerate and ruins
recognition, so a -60 dBFS Gaussian dither is added: a real microphone's noise floor.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from math import gcd

import numpy as np
import soundfile as sf
from scipy.signal import resample_poly

log = logging.getLogger(__name__)

#: The sample rate of pocketsphinx's US English acoustic model.
TARGET_RATE = 16000
#: RMS level below which a recording counts as silence.
SILENCE_DBFS = -50.0
#: Recordings shorter than this (seconds) count as empty.
MIN_DURATION_S = 0.15
#: A sample at or above this magnitude counts as clipped.
CLIP_LEVEL = 0.999


@dataclass(frozen=True)
class LevelReport:
    """What the front end found in a recording.

    Attributes
    ----------
    duration_s : float
        Length in seconds.
    rms_dbfs : float
        RMS level in dB relative to full scale (``-inf`` for all zeros).
    peak : float
        Largest magnitude, in [0, 1].
    clipped_fraction : float
        Fraction of samples at full scale.
    """

    duration_s: float
    rms_dbfs: float
    peak: float
    clipped_fraction: float

    @property
    def silent(self) -> bool:
        """True when there is nothing to recognise (too short or too quiet)."""
        return self.duration_s < MIN_DURATION_S or self.rms_dbfs < SILENCE_DBFS

    @property
    def clipped(self) -> bool:
        """True when more than 0.1 % of the samples sit at full scale."""
        return self.clipped_fraction > 1e-3


def read_wav(path: str | os.PathLike) -> tuple[np.ndarray, int]:
    """Read an audio file.

    Returns
    -------
    samples : ndarray of float32, shape (n_samples, n_channels)
    rate : int
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"audio file {str(path)!r} does not exist")
    try:
        samples, rate = sf.read(os.fspath(path), dtype="float32", always_2d=True)
    except sf.LibsndfileError as exc:
        raise ValueError(f"{str(path)!r} is not a readable audio file: {exc}") from exc
    return samples, int(rate)


def to_mono_16k(samples: np.ndarray, rate: int, strict: bool = False) -> np.ndarray:
    """Bring audio to the recogniser's format.

    Parameters
    ----------
    samples : ndarray, shape (n_samples,) or (n_samples, n_channels)
        Float samples in [-1, 1] or int16 samples.
    rate : int
        Sample rate in Hz.
    strict : bool
        Refuse (``ValueError``) instead of resampling or mixing down.

    Returns
    -------
    ndarray of float32, shape (n_out,)
        Mono samples at :data:`TARGET_RATE`.
    """
    x = np.asarray(samples)
    if x.dtype == np.int16:
        x = x.astype(np.float32) / 32768.0
    x = np.asarray(x, dtype=np.float32)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[1] == 0:
        raise ValueError(f"samples must have shape (n,) or (n, channels), got {x.shape}")
    if not isinstance(rate, int | np.integer) or rate <= 0:
        raise ValueError(f"rate must be a positive integer in Hz, got {rate!r}")
    if x.shape[1] != 1:
        if strict:
            raise ValueError(f"audio has {x.shape[1]} channels; the recogniser needs mono")
        log.info("mixing %d channels down to mono", x.shape[1])
    mono = x.mean(axis=1)
    if rate != TARGET_RATE:
        if strict:
            raise ValueError(f"audio is sampled at {rate} Hz; the recogniser needs {TARGET_RATE}")
        if rate < 8000:
            raise ValueError(f"audio is sampled at {rate} Hz; below 8000 Hz speech is unusable")
        mono = resample(mono, int(rate), TARGET_RATE)
    return mono


def resample(samples: np.ndarray, rate: int, target: int) -> np.ndarray:
    """Mono samples, shape (n,), from ``rate`` to ``target`` Hz (polyphase), as float32."""
    if rate == target:
        return np.asarray(samples, dtype=np.float32)
    g = gcd(rate, target)
    log.debug("resampling %d Hz -> %d Hz", rate, target)
    return resample_poly(samples, target // g, rate // g).astype(np.float32)


def levels(samples: np.ndarray, rate: int = TARGET_RATE) -> LevelReport:
    """Measure duration, RMS level, peak and clipping of mono float samples, shape (n,)."""
    x = np.asarray(samples, dtype=np.float64)
    if x.size == 0:
        return LevelReport(0.0, float("-inf"), 0.0, 0.0)
    rms = float(np.sqrt(np.mean(x * x)))
    peak = float(np.max(np.abs(x)))
    return LevelReport(
        duration_s=x.size / rate,
        rms_dbfs=20 * np.log10(rms) if rms > 0 else float("-inf"),
        peak=peak,
        clipped_fraction=float(np.mean(np.abs(x) >= CLIP_LEVEL)),
    )


def dither(samples: np.ndarray, level_dbfs: float | None, rng: np.random.Generator) -> np.ndarray:
    """Add Gaussian noise with RMS ``level_dbfs`` (``None``: no dither) to samples, shape (n,)."""
    x = np.asarray(samples, dtype=np.float32)
    if level_dbfs is None:
        return x
    sigma = 10.0 ** (level_dbfs / 20.0)
    return x + rng.normal(0.0, sigma, x.shape).astype(np.float32)


def to_pcm16(samples: np.ndarray) -> bytes:
    """Float samples, shape (n,), to little-endian 16-bit PCM bytes (saturating)."""
    x = np.clip(np.asarray(samples, dtype=np.float32) * 32768.0, -32768, 32767)
    return np.round(x).astype("<i2").tobytes()
