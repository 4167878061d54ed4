"""A second synthesiser family: CMU Flite (Debian's ``flite``), for evaluation only.

espeak-ng (formant synthesis) speaks every training utterance, and the recognisers' settings
and correctors were chosen on its voices. Flite's voices are another family (diphone and
statistical-parametric "clustergen" voices recorded from real speakers: ``slt`` US female,
``rms`` US male, ``awb`` Scottish male, ``kal16`` US male diphone), so a benchmark on them
measures what the recogniser does with speech it was not tuned on. **Flite is used for nothing
else**: not for training, not for tuning, not for the prompt (the tests check that no training
voice is a Flite voice).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass

import numpy as np
import soundfile as sf

from apprentice.speech.tts import SynthesisError

#: Flite's built-in voices that speak at 16 kHz (``kal`` is an 8 kHz diphone voice).
FLITE_VOICES = ("slt", "rms", "awb", "kal16")


@dataclass(frozen=True)
class FliteVoice:
    """How Flite speaks.

    Parameters
    ----------
    name : str
        One of :data:`FLITE_VOICES`.
    stretch : float
        Duration stretch, 0.7..1.4 (Flite's ``duration_stretch``: above 1 is slower).
    pitch_hz : int or None
        Mean F0 target in Hz (``int_f0_target_mean``), 60..300; None keeps the voice's own.
    """

    name: str = "slt"
    stretch: float = 1.0
    pitch_hz: int | None = None

    def __post_init__(self) -> None:
        if self.name not in FLITE_VOICES:
            raise ValueError(f"FliteVoice.name must be one of {FLITE_VOICES}, got {self.name!r}")
        if not 0.7 <= self.stretch <= 1.4:
            raise ValueError(f"FliteVoice.stretch must be in [0.7, 1.4], got {self.stretch!r}")
        if self.pitch_hz is not None and not 60 <= self.pitch_hz <= 300:
            raise ValueError(f"FliteVoice.pitch_hz must be in [60, 300], got {self.pitch_hz!r}")

    @property
    def label(self) -> str:
        """E.g. ``"flite:slt/x1.10/f0-180"``."""
        f0 = f"/f0-{self.pitch_hz}" if self.pitch_hz else ""
        return f"flite:{self.name}/x{self.stretch:.2f}{f0}"


class FliteSynthesiser:
    """Text to speech with the ``flite`` binary (``apt-get install flite``)."""

    def __init__(self, binary: str = "flite", timeout: float = 30.0) -> None:
        self.binary = binary
        self.timeout = timeout

    def synthesise(self, text: str, voice: FliteVoice | None = None) -> tuple[np.ndarray, int]:
        """Speak ``text``; returns float32 samples, shape (n,), and the rate (16 kHz)."""
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"text must be a non-empty string, got {text!r}")
        v = voice or FliteVoice()
        found = shutil.which(self.binary)
        if found is None:
            raise SynthesisError("flite not found: install it with 'apt-get install flite'")
        cmd = [found, "-voice", v.name, "--setf", f"duration_stretch={v.stretch}"]
        if v.pitch_hz:
            cmd += ["--setf", f"int_f0_target_mean={v.pitch_hz}"]
        with tempfile.TemporaryDirectory(prefix="apprentice-flite-") as tmp:
            out = os.path.join(tmp, "speech.wav")
            try:
                proc = subprocess.run([*cmd, "-t", text, "-o", out], capture_output=True,
                                      timeout=self.timeout, check=False)  # fmt: skip
            except subprocess.TimeoutExpired as exc:
                raise SynthesisError(f"flite took longer than {self.timeout} s") from exc
            if proc.returncode != 0 or not os.path.exists(out):
                err = proc.stderr.decode(errors="replace").strip()
                raise SynthesisError(f"flite failed for voice {v.name!r}: {err or 'no audio'}")
            samples, rate = sf.read(out, dtype="float32")
        return np.asarray(samples, dtype=np.float32).reshape(-1), int(rate)
