"""Snapping a corrected sentence onto the nearest sentence of the domain.

A sentence the command grammar accepts is left alone. Any other sentence is replaced by the
nearest domain sentence (word-level Levenshtein distance, normalised by the longer length) when
that is at most ``max_distance`` away; otherwise it is returned unchanged, for the NLU's
statistical fallback to try.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rapidfuzz import process
from rapidfuzz.distance import Levenshtein


@dataclass(frozen=True)
class Snap:
    """The snapper's answer.

    Attributes
    ----------
    text : str
        The sentence after snapping.
    distance : float
        Normalised word distance from the input (0 if unchanged).
    snapped : bool
        Whether ``text`` differs from the input.
    """

    text: str
    distance: float
    snapped: bool


class Snapper:
    """Nearest-sentence snapping.

    Parameters
    ----------
    sentences : sequence of str
        The domain sentences (spoken form).
    accepts : callable, optional
        ``accepts(text) -> bool``: whether the grammar accepts a sentence (such sentences are
        never snapped). Without it only the sentences themselves count as accepted.
    max_distance : float
        Largest normalised word distance at which a sentence is snapped.
    """

    def __init__(
        self,
        sentences: Sequence[str],
        accepts: Callable[[str], bool] | None = None,
        max_distance: float = 0.34,
    ) -> None:
        if not sentences:
            raise ValueError("Snapper needs at least one sentence")
        if not 0.0 <= max_distance <= 1.0:
            raise ValueError(f"max_distance must be in [0, 1], got {max_distance!r}")
        self.sentences = list(dict.fromkeys(sentences))
        self._known = set(self.sentences)
        self.accepts = accepts
        self.max_distance = max_distance
        words = sorted({w for s in self.sentences for w in s.split()})
        self._codes = {w: chr(0xE000 + k) for k, w in enumerate(words)}
        self._encoded = [self._encode(s) for s in self.sentences]

    def _encode(self, text: str) -> str:
        """One private-use character per word, so that string distance is word distance
        (every word outside the domain is the same character, which matches no domain word)."""
        return "".join(self._codes.get(w, "\uf8ff") for w in text.split())

    def snap(self, text: str) -> Snap:
        """Snap ``text`` (spoken form) onto the domain; see the module docstring."""
        if not text or text in self._known or (self.accepts is not None and self.accepts(text)):
            return Snap(text, 0.0, False)
        query = self._encode(text)
        best = process.extractOne(query, self._encoded, scorer=Levenshtein.normalized_distance)
        if best is None or best[1] > self.max_distance:
            return Snap(text, 0.0 if best is None else float(best[1]), False)
        return Snap(self.sentences[best[2]], float(best[1]), True)
