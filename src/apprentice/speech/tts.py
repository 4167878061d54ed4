"""Speech synthesis with espeak-ng.

The synthesiser calls Debian's ``espeak-ng`` binary (``apt-get install espeak-ng``) with
``--stdout`` and reads the WAV it writes. The binary was chosen over a PyPI wheel of the
library (``espeakng-loader``) because it is already part of the machine set-up, needs no extra
Python dependency, and a crash in the synthesiser cannot take the dialogue process with it.

Playback on a sound device uses the optional ``sounddevice`` package
(:mod:`apprentice.speech.device`); where it or PortAudio or a device is missing,
:meth:`Synthesiser.play` raises :class:`AudioDeviceError` and callers fall back to writing WAV
files.
"""

from __future__ import annotations

import functools
import io
import logging
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile as sf

from apprentice.fileio import replacing
from apprentice.speech.device import play

log = logging.getLogger(__name__)

#: Environment variable that overrides the espeak-ng binary (a path or a name on PATH).
ESPEAK_ENV = "APPRENTICE_ESPEAK"


class SynthesisError(RuntimeError):
    """espeak-ng is missing or failed; the message says what to install or what went wrong."""


@dataclass(frozen=True)
class Voice:
    """How espeak-ng speaks.

    Parameters
    ----------
    name : str
        espeak-ng voice, optionally with a variant after ``+`` (``"en-us"``, ``"en-gb+f2"``,
        ``"en-gb-scotland+m3"``). The language is the part before ``+``.
    speed : int
        Words per minute, 80..450 (espeak-ng ``-s``).
    pitch : int
        Pitch adjustment 0..99 (espeak-ng ``-p``).
    amplitude : int
        Amplitude 0..200 (espeak-ng ``-a``).
    """

    name: str = "en-us"
    speed: int = 165
    pitch: int = 50
    amplitude: int = 100

    def __post_init__(self) -> None:
        for field, lo, hi in (("speed", 80, 450), ("pitch", 0, 99), ("amplitude", 0, 200)):
            value = getattr(self, field)
            if not isinstance(value, int) or not lo <= value <= hi:
                raise ValueError(f"Voice.{field} must be an int in [{lo}, {hi}], got {value!r}")
        if not self.name or any(c.isspace() for c in self.name):
            raise ValueError(f"Voice.name must be a voice such as 'en-us+f2', got {self.name!r}")

    @property
    def language(self) -> str:
        """The espeak-ng language/voice part of :attr:`name` (before any ``+variant``)."""
        return self.name.split("+", 1)[0]

    @property
    def label(self) -> str:
        """A short identifier, e.g. ``"en-gb+f2/s150/p60"``."""
        return f"{self.name}/s{self.speed}/p{self.pitch}"


def find_espeak(binary: str | os.PathLike | None = None) -> str:
    """Locate the espeak-ng binary.

    Parameters
    ----------
    binary : str or path, optional
        A path or a command name. Defaults to ``$APPRENTICE_ESPEAK`` or ``espeak-ng``.

    Returns
    -------
    str
        Absolute path of the binary.

    Raises
    ------
    SynthesisError
        When the binary cannot be found, naming the package to install.
    """
    wanted = str(binary or os.environ.get(ESPEAK_ENV) or "espeak-ng")
    found = shutil.which(wanted)
    if found is None:
        raise SynthesisError(
            f"espeak-ng not found (looked for {wanted!r}). Install it with "
            "'apt-get install espeak-ng' (Debian/Ubuntu) or point "
            f"${ESPEAK_ENV} at the binary."
        )
    return found


@functools.lru_cache(maxsize=4)
def available_voices(binary: str) -> tuple[frozenset[str], frozenset[str]]:
    """Voices and variants the espeak-ng ``binary`` knows.

    espeak-ng silently falls back to its default voice for an unknown name, so names are checked
    against its own lists (``--voices`` and ``--voices=variant``).

    Returns
    -------
    languages : frozenset of str
        Language/voice names (``en-us``, ``en-gb-scotland``, ...).
    variants : frozenset of str
        Variant names (``m3``, ``f2``, ``klatt``, ...).
    """

    def table(arg: str) -> list[list[str]]:
        out = subprocess.run([binary, arg], capture_output=True, text=True, timeout=10, check=True)
        return [line.split() for line in out.stdout.splitlines()[1:] if line.strip()]

    languages = {row[1] for row in table("--voices")} | {
        row[4].split("/")[-1].lower() for row in table("--voices") if len(row) > 4
    }
    variants = {row[4].split("/")[-1] for row in table("--voices=variant") if len(row) > 4}
    return frozenset(languages), frozenset(variants)


class Synthesiser:
    """Text to speech with espeak-ng.

    Parameters
    ----------
    voice : Voice, optional
        Voice, speed, pitch and amplitude; ``Voice()`` (US English) by default.
    binary : str or path, optional
        The espeak-ng binary; see :func:`find_espeak`. Checked when first used.
    timeout : float
        Seconds after which one synthesis call is abandoned.
    """

    def __init__(
        self,
        voice: Voice | None = None,
        binary: str | os.PathLike | None = None,
        timeout: float = 30.0,
    ) -> None:
        self.voice = voice or Voice()
        self.binary = binary
        self.timeout = timeout

    def synthesise(self, text: str, voice: Voice | None = None) -> tuple[np.ndarray, int]:
        """Speak ``text`` into samples.

        Parameters
        ----------
        text : str
            What to say (plain text, not SSML).
        voice : Voice, optional
            Overrides the synthesiser's voice for this call.

        Returns
        -------
        samples : ndarray of float32, shape (n_samples,)
            Mono audio in [-1, 1].
        rate : int
            Sample rate in Hz (espeak-ng speaks at 22050 Hz).
        """
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"text must be a non-empty string, got {text!r}")
        v = voice or self.voice
        binary = find_espeak(self.binary)
        languages, variants = available_voices(binary)
        language, _, variant = v.name.partition("+")
        if language not in languages or (variant and variant not in variants):
            raise SynthesisError(
                f"espeak-ng has no voice {v.name!r} (see 'espeak-ng --voices' and "
                "'espeak-ng --voices=variant')"
            )
        cmd = [
            binary,
            "-v", v.name, "-s", str(v.speed), "-p", str(v.pitch), "-a", str(v.amplitude),
            "--stdout", "--", text,
        ]  # fmt: skip
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=self.timeout, check=False)
        except subprocess.TimeoutExpired as exc:
            raise SynthesisError(f"espeak-ng took longer than {self.timeout} s") from exc
        if proc.returncode != 0 or not proc.stdout:
            err = proc.stderr.decode(errors="replace").strip()
            raise SynthesisError(f"espeak-ng failed for voice {v.name!r}: {err or 'no audio'}")
        samples, rate = sf.read(io.BytesIO(proc.stdout), dtype="float32")
        return np.asarray(samples, dtype=np.float32).reshape(-1), int(rate)

    def to_wav(self, text: str, path: str | os.PathLike, voice: Voice | None = None) -> Path:
        """Speak ``text`` into a 16-bit PCM WAV file (written atomically) and return its path."""
        samples, rate = self.synthesise(text, voice)
        return write_wav(path, samples, rate)

    def play(self, text: str, voice: Voice | None = None, blocking: bool = True) -> None:
        """Speak ``text`` on the default sound device (``blocking=False`` returns at once).

        Raises
        ------
        AudioDeviceError
            When ``sounddevice``, PortAudio or an output device is missing.
        """
        samples, rate = self.synthesise(text, voice)
        play(samples, rate, blocking=blocking)


def write_wav(path: str | os.PathLike, samples: np.ndarray, rate: int) -> Path:
    """Write mono float samples, shape (n_samples,), as 16-bit PCM WAV via a temp file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as tmp:
        sf.write(
            tmp, np.asarray(samples, dtype=np.float32), int(rate), subtype="PCM_16", format="WAV"
        )
    return path
