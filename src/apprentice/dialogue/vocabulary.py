"""The domain vocabulary in one place: the fixed lexicon and the knowledge base's workpieces.

The NLU (slot phrases, spelling correction), the recogniser's language (its sentences, the
Whisper prompt) and the NLG all take their workpiece words from a :class:`Vocabulary`. The fixed
tables of :mod:`apprentice.dialogue.lexicon` are its base; :meth:`Vocabulary.from_workpieces`
adds what the knowledge base says of each workpiece (its name, label, aliases and parts, from a
:class:`~apprentice.messages.Workpieces` message), so that a workpiece added as data is understood
once the vocabulary is reloaded, without a change of code.

>>> from apprentice.messages import PartInfo, WorkpieceInfo
>>> v = Vocabulary.from_workpieces([WorkpieceInfo(name="cat", aliases=("kitty", "the cat"),
...                                              parts=(PartInfo(name="outline"),))])
>>> v.figurine_aliases["kitty"], v.figurine_aliases["cat"]
('cat', 'cat')
>>> v.figurine_value(1)
'figurine_one'
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType

from apprentice.dialogue.lexicon import (
    FIGURINE_ALIASES,
    FIGURINE_NAMES,
    FIGURINE_NOUNS,
    GLUE_TYPES,
    NUMBER_WORDS,
    ORDINALS,
    PARAMETER_WORDS,
    PARTS,
    figurine_number_table,
)
from apprentice.messages import WorkpieceInfo

__all__ = ["Vocabulary"]

log = logging.getLogger(__name__)

_ARTICLES = ("the ", "a ", "an ")


@dataclass(frozen=True, eq=False)
class Vocabulary:
    """The words of the gluing domain that name slot values.

    Attributes
    ----------
    figurine_aliases : mapping of str to str
        Phrase (lower case, single spaces, no article) -> canonical figurine.
    figurine_numbers : mapping of int to str
        Number -> canonical figurine ("figurine 2").
    parts : mapping of str to str
        Phrase -> canonical part.
    spoken_names : mapping of str to str
        Canonical figurine -> how the NLG names it ("the bear", "the cat").
    """

    figurine_aliases: Mapping[str, str]
    figurine_numbers: Mapping[int, str]
    parts: Mapping[str, str]
    spoken_names: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def default(cls) -> Vocabulary:
        """The lexicon's fixed tables only."""
        return cls(
            MappingProxyType(dict(FIGURINE_ALIASES)),
            MappingProxyType(figurine_number_table()),
            MappingProxyType(dict(PARTS)),
            MappingProxyType(dict(FIGURINE_NAMES)),
        )

    @classmethod
    def from_workpieces(cls, workpieces: Iterable[WorkpieceInfo]) -> Vocabulary:
        """The lexicon plus every workpiece's name, label, aliases and parts.

        A workpiece's phrase that already names something else (a part, a glue type, a
        parameter, another workpiece of the lexicon) is left out with a warning, and so are
        "figurine 3" and "third figurine", which give the workpiece its number instead.
        """
        aliases = dict(FIGURINE_ALIASES)
        numbers = figurine_number_table()
        parts = dict(PARTS)
        spoken = dict(FIGURINE_NAMES)
        taken = set(GLUE_TYPES) | set(PARAMETER_WORDS) | set(PARTS)
        workpieces = list(workpieces)
        in_store = {w.name for w in workpieces}
        for w in workpieces:
            for part in w.parts:
                parts.setdefault(part.name.replace("_", " ").lower(), part.name)
            for phrase in (_plain(p) for p in (w.name.replace("_", " "), w.label, *w.aliases)):
                number = _number_phrase(phrase)
                owner = aliases.get(phrase)
                if number is not None:
                    numbers[number] = w.name
                elif phrase in taken or (owner not in (None, w.name) and owner in in_store):
                    log.warning("workpiece %s: %r already means something else", w.name, phrase)
                elif phrase:
                    aliases[phrase] = w.name  # over the lexicon's word for a figurine not stored
            spoken.setdefault(w.name, "the " + _plain(w.label or w.name.replace("_", " ")))
        return cls(
            MappingProxyType(aliases),
            MappingProxyType(numbers),
            MappingProxyType(parts),
            MappingProxyType(spoken),
        )

    # -- what the NLU needs

    @cached_property
    def phrases(self) -> Mapping[tuple[str, ...], tuple[str, str]]:
        """Word tuple -> (slot, canonical value), for every slot phrase."""
        table: dict[tuple[str, ...], tuple[str, str]] = {}
        for words, slot in (
            (GLUE_TYPES, "glue_type"),
            (self.parts, "part"),
            (self.figurine_aliases, "figurine"),
            (PARAMETER_WORDS, "parameter"),
        ):
            for phrase, value in words.items():
                table[tuple(phrase.split())] = (slot, value)
        return MappingProxyType(table)

    @cached_property
    def longest_phrase(self) -> int:
        """Words in the longest slot phrase."""
        return max(len(p) for p in self.phrases)

    def figurine_value(self, number: float) -> str | None:
        """The canonical figurine for its number ("figurine 2"), or None."""
        if not math.isfinite(number) or number != int(number):
            return None
        return self.figurine_numbers.get(int(number))

    def spoken_name(self, figurine: str) -> str:
        """How to name a figurine in a sentence ("the bear", "the cat")."""
        return self.spoken_names.get(figurine) or "the " + figurine.replace("_", " ")

    # -- what the recogniser needs

    @cached_property
    def words(self) -> frozenset[str]:
        """Every word of the slot phrases (what spelling correction and the recogniser know)."""
        out = {w for phrase in self.phrases for w in phrase}
        out.update(FIGURINE_NOUNS, NUMBER_WORDS, ORDINALS)
        return frozenset(out)

    def workpiece_phrases(self) -> list[str]:
        """The phrases naming a workpiece, sorted."""
        return sorted(self.figurine_aliases)

    def sentences(self) -> list[str]:
        """Spoken sentences that name every workpiece and its parts, for the recogniser's
        language model ("glue the outline of the cat")."""
        parts = sorted(set(self.parts.values()))
        out = []
        for k, phrase in enumerate(self.workpiece_phrases()):
            out += [
                f"glue the {parts[k % len(parts)]} of the {phrase}",
                f"teach me the {phrase}",
                f"the {phrase}",
            ]
        return out

    def prompt(self) -> str:
        """A sentence with the domain's words, for a recogniser that takes a prompt (Whisper)."""
        pieces = sorted({p for p in self.parts} | {a for a in self.figurine_aliases})
        return (
            "Gluing the outline of a figurine, continuous or point glue, speeds in millimetres "
            "per second: " + ", ".join(pieces) + "."
        )


def _plain(phrase: str | None) -> str:
    """A phrase in lower case with single spaces and no leading article ("The Cat" -> "cat")."""
    text = " ".join((phrase or "").lower().split())
    for article in _ARTICLES:
        if text.startswith(article):
            return text[len(article) :]
    return text


def _number_phrase(phrase: str) -> int | None:
    """The number of "figurine 3", "figurine three" or "third figurine", else None."""
    words = phrase.split()
    if len(words) != 2:
        return None
    noun, value = (words[0], words[1]) if words[0] in FIGURINE_NOUNS else (words[1], words[0])
    if noun not in FIGURINE_NOUNS:
        return None
    if value.isdigit():
        return int(value)
    return NUMBER_WORDS.get(value, ORDINALS.get(value))
