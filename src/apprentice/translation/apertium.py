"""Apertium (rule-based, offline) as a :class:`~apprentice.translation.base.Translator`.

Debian ships the engine (``apertium``) and the English-Spanish pair (``apertium-eng-spa``):
``echo "detén el robot" | apertium spa-eng`` prints ``Detain the robot``. Apertium marks the
words it does not know with ``*`` (unknown to its dictionary), ``#`` (no generated form) and
``@`` (no transfer); they are kept here, and stripped by
:func:`~apprentice.translation.glossary.strip_unknown_marks` where the reader needs plain text.
"""

from __future__ import annotations

import functools
import logging
import shutil
import subprocess

from apprentice.translation.base import TranslationError

__all__ = ["ApertiumTranslator", "apertium_code"]

log = logging.getLogger(__name__)

#: ISO 639-1 -> Apertium's ISO 639-3 codes
_CODES = {"en": "eng", "es": "spa", "ca": "cat", "fr": "fra", "pt": "por", "it": "ita"}


def apertium_code(language: str) -> str:
    """Apertium's three-letter code of an ISO 639-1 (or already 639-3) language code."""
    return _CODES.get(language, language)


class ApertiumTranslator:
    """Translation by the ``apertium`` binary, one subprocess per text.

    Parameters
    ----------
    binary : str
        The ``apertium`` command (looked up on ``PATH``).
    timeout_s : float
        How long one translation may take before :class:`TranslationError`.
    """

    def __init__(self, binary: str = "apertium", timeout_s: float = 20.0):
        self.binary = binary
        self.timeout_s = timeout_s

    @functools.cached_property
    def _executable(self) -> str:
        path = shutil.which(self.binary)
        if path is None:
            raise TranslationError(
                f"the Apertium engine {self.binary!r} is not installed "
                "(apt-get install apertium apertium-eng-spa)"
            )
        return path

    @functools.cached_property
    def pairs(self) -> frozenset[str]:
        """The installed language pairs (``apertium -l``), such as ``spa-eng``."""
        try:
            out = subprocess.run(
                [self._executable, "-l"],
                capture_output=True,
                text=True,
                timeout=self.timeout_s,
                check=False,
            ).stdout
        except subprocess.TimeoutExpired as exc:
            raise TranslationError(f"'apertium -l' took more than {self.timeout_s} s") from exc
        return frozenset(line.strip() for line in out.splitlines() if line.strip())

    def pair(self, source: str, target: str) -> str:
        """The Apertium pair name for ``source`` -> ``target``; raises if not installed."""
        name = f"{apertium_code(source)}-{apertium_code(target)}"
        if name not in self.pairs:
            have = ", ".join(sorted(self.pairs)) or "none"
            raise TranslationError(
                f"Apertium has no {source}->{target} pair {name!r} (installed: {have}); "
                f"install the Debian package apertium-{'-'.join(sorted(name.split('-')))}"
            )
        return name

    def translate(self, text: str, source: str, target: str) -> list[str]:
        """The one translation Apertium gives (it has no n-best), marks of unknown words kept."""
        pair = self.pair(source, target)
        try:
            done = subprocess.run(
                [self._executable, pair],
                input=text,
                capture_output=True,
                text=True,
                timeout=self.timeout_s,
                check=False,
            )
        except subprocess.TimeoutExpired as exc:
            raise TranslationError(
                f"apertium {pair} took more than {self.timeout_s} s on {text[:60]!r}"
            ) from exc
        if done.returncode != 0:
            raise TranslationError(f"apertium {pair} failed: {done.stderr.strip()[:200]}")
        out = " ".join(done.stdout.split())
        log.debug("apertium %s: %r -> %r", pair, text, out)
        return [out]
