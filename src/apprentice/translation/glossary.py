"""A domain glossary applied around a translation, and the clean-up of an engine's marks.

A :class:`Glossary` is two ordered lists of regular-expression rewrites: ``before`` on the
source text (domain words the engine mistranslates are put in the target language directly,
"detén" -> "stop"), ``after`` on the engine's output ("millimetres by second" -> "millimetres
per second").
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

__all__ = ["Glossary", "strip_unknown_marks"]

_MARKS = re.compile(r"(?<![\w/])[*#@~]+(?=[^\W\d_])")


def strip_unknown_marks(text: str) -> str:
    """Remove Apertium's ``*``/``#``/``@``/``~`` marks before words (``#paste`` -> ``paste``)."""
    return " ".join(_MARKS.sub("", text.replace("/*", "/")).split())


def _compile(rules: list[tuple[str, str]]) -> list[tuple[re.Pattern, str]]:
    return [(re.compile(pattern, re.IGNORECASE), repl) for pattern, repl in rules]


@dataclass
class Glossary:
    """Rewrites before and after the translation, in order (``re.sub`` patterns, ignoring case).

    Parameters
    ----------
    before, after : list of (pattern, replacement)
        Applied to the source text and to the translation, respectively.
    """

    before: list[tuple[str, str]] = field(default_factory=list)
    after: list[tuple[str, str]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._before = _compile(self.before)
        self._after = _compile(self.after)

    def prepare(self, text: str) -> str:
        """The source text with the ``before`` rewrites applied."""
        return _apply(self._before, text)

    def finish(self, text: str) -> str:
        """The translation, unknown-word marks stripped, with the ``after`` rewrites applied."""
        return _apply(self._after, strip_unknown_marks(text))


def _apply(rules: list[tuple[re.Pattern, str]], text: str) -> str:
    for pattern, repl in rules:
        text = pattern.sub(repl, text)
    return " ".join(text.split())
