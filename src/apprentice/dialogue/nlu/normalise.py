"""Pre-processing of operator text before the grammar sees it.

The steps, in order:

1. lower case, Unicode NFKC, typographic apostrophes, thousands separators (``"1,000,000"`` ->
   ``"1000000"``), decimal commas (``"2,5"`` -> ``"2.5"``);
2. abbreviations: ``mm/s``, ``mm/sec``, ``cm/s``, ``cont.`` (continuous), ``pt.`` (point),
   ``fig.`` (figurine), ``no.``/``#`` (number) ..., and contractions (``don't`` -> ``do not``,
   ``whats`` -> ``what is``);
3. tokenisation into words, numbers and unit tokens (``mm/s``, ``cm/s``, ``m/s``, ``in/s``); a
   number keeps its sign and exponent (``-20``, ``1e-3``, ``1e308``), so that its value is never
   changed, only used or refused (:mod:`apprentice.dialogue.quantities`);
4. spelling: a word outside the domain vocabulary is replaced by the closest vocabulary word
   within one edit (two for words of seven letters or more; optimal string alignment distance,
   so a swap of two letters counts as one edit), found with rapidfuzz; a three-letter word is
   only corrected towards a longer one;
5. units written out: ``millimetres per second`` -> ``mm/s``, ``centimeters a second`` ->
   ``cm/s``, ``millimetres`` -> ``mm``;
6. numbers written as words: ``thirty five`` -> ``35``, ``two hundred and ten`` -> ``210``,
   ``twelve point five`` -> ``12.5``; a lone ``one`` stays a word unless a number is clearly
   meant ("figurine one", "one millimetre"); ``minus``/``negative`` before a number is its sign;
7. filler words (``please``, ``uh``, ``just``, ...) are dropped.

Between steps 3 and 4, a gerund after a request that takes one (``would you mind``, ``how
about``, ``what about``) becomes its verb when the vocabulary has it, so that the order's rule
reads it: "would you mind restarting the job" -> "would you mind restart the job" (before the
spelling step, which would make "restarting" the known "starting").
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Callable, Iterable
from functools import lru_cache

from rapidfuzz import process
from rapidfuzz.distance import OSA

from apprentice.dialogue.lexicon import (
    COMMON_WORDS,
    FIGURINE_NOUNS,
    FILLERS,
    NUMBER_WORDS,
    SIGN_WORDS,
)

__all__ = ["Normaliser", "number_value", "tokenise"]

_ABBREVIATIONS: tuple[tuple[re.Pattern[str], str | Callable[[re.Match[str]], str]], ...] = tuple(
    (re.compile(p), r)
    for p, r in (
        (r"[\u2018\u2019\u00b4`]", "'"),
        (r"[\u2212\u2013]", "-"),  # the minus sign and the en dash
        (r"(?<![\d.,])(\d{1,3})((?:,\d{3})+)(?![\d,])", lambda m: m[1] + m[2].replace(",", "")),
        (r"(\d),(\d)", r"\1.\2"),
        (r"(?<![a-z0-9.])-\s+(?=\d)", "-"),
        (r"(\d)\s*(?=[a-z])(?!e[+-]?\d)", r"\1 "),
        (r"\b(mm|cm|m|in)\s*/\s*(?:s|sec|secs|second)\b", r" \1/s "),
        (r"\b(mm|cm|m)ps\b", r" \1/s "),
        (r"\bmm\s*/\s*min\b", " mm/min "),
        (r"\bcont(?:in)?\b\.?", " continuous "),
        (r"\bpts?\.", " point "),
        (r"\bfig\b\.?", " figurine "),
        (r"\b(?:no|nr|num)\.\s*(?=\d)", " number "),
        (r"#\s*(?=\d)", " number "),
        (r"\bspd\b", " speed "),
        (r"\bapprox\b\.?", " "),
        (r"&", " and "),
        (r"\bw/", " with "),
        (r"\bokey\b|\bk\b", " okay "),
        (r"\b(?:teh|hte)\b", "the"),
        # contractions, with or without the apostrophe
        (r"\b(what|that|it|there|here|where|how|who)'?s\b", r"\1 is"),
        (r"\blet'?s\b", "let us"),
        (r"\bi'?m\b", "i am"),
        (r"\bcan'?t\b", "can not"),
        (r"\bwon'?t\b", "will not"),
        (r"\b(do|does|did|is|are|was|were|should|could|would|have|has|must)n'?t\b", r"\1 not"),
        (r"\b(i|you|we|they|it|that)'ll\b", r"\1 will"),
        (r"\b(you|they)'?re\b|\b(we)'re\b", lambda m: f"{m[1] or m[2]} are"),  # not "were"
        (r"\b(i|you|we|they)'ve\b", r"\1 have"),
        (r"\b(i|you|we|they)'d\b", r"\1 would"),
        (r"\b([a-z]{3,})'s\b", r"\1"),  # possessive (after the "what's" -> "what is" above)
        (r"\bonto\b", "on to"),  # "move onto the rabbit", as the templates say it
        # the idiom, not a spot of glue: "spot on" with nothing it could be on
        (r"\bspot on\b(?!\s*(?:the|a|an|this|that|it|its|each|every|both|top)\b)", "exactly"),
        (r"\bgonna\b", "going to"),
        (r"\bwanna\b", "want to"),
    )
)

_TOKEN = re.compile(
    r"[a-z]+/(?:s|min)|(?:(?<![a-z0-9.])-)?\d+(?:\.\d+)?(?:e[+-]?\d+)?|[a-z]+(?:'[a-z]+)?|<[a-z_]+>"
)

_UNIT_PHRASES: tuple[tuple[re.Pattern, str], ...] = tuple(
    (re.compile(p), r)
    for p, r in (
        (r"\b(?:millimet(?:er|re)s?|mms?|millis?)\s+(?:per|a|an|each|every)\s+(?:s|sec|secs|"
         r"second)\b", "mm/s"),
        (r"\b(?:centimet(?:er|re)s?|cms?)\s+(?:per|a|an|each|every)\s+(?:s|sec|secs|second)\b",
         "cm/s"),
        (r"\b(?:met(?:er|re)s?)\s+(?:per|a|an|each|every)\s+(?:s|sec|secs|second)\b", "m/s"),
        (r"\b(?:inch(?:es)?)\s+(?:per|a|an|each|every)\s+(?:s|sec|secs|second)\b", "in/s"),
        (r"\b(?:millimet(?:er|re)s?|mm)\s+(?:per|a|an|each|every)\s+min(?:ute)?\b", "mm/min"),
        (r"\bmillimet(?:er|re)s?\b", "mm"),
        (r"\bcentimet(?:er|re)s?\b", "cm"),
    )
)  # fmt: skip

_SCALES = {"hundred": 100, "thousand": 1000}
_UNIT_TOKENS = frozenset({"mm/s", "cm/s", "m/s", "in/s", "mm/min", "mm", "cm"})
_ONE_CONTEXT = frozenset({*FIGURINE_NOUNS, "task", "model", "number", "skill"})
#: words after which an order is said as a gerund ("would you mind gluing", "how about using")
_GERUND_TAKERS = frozenset({"mind", "about"})


def tokenise(text: str) -> list[str]:
    """Lower-case ``text`` and split it into tokens, expanding abbreviations (steps 1-3)."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    text = unicodedata.normalize("NFKC", text).lower()
    for pattern, repl in _ABBREVIATIONS:
        text = pattern.sub(repl, text)
    return _TOKEN.findall(text)


def number_value(token: str) -> float | None:
    """The value of a digit token (``"12.5"`` -> 12.5, ``"-20"`` -> -20.0, ``"1e400"`` -> inf),
    or None."""
    if token[:1].isdigit() or (token[:1] == "-" and token[1:2].isdigit()):
        try:
            return float(token)
        except ValueError:
            return None
    return None


def _is_number_word(tok: str) -> bool:
    return tok in NUMBER_WORDS or tok in _SCALES


def _words_to_numbers(tokens: list[str]) -> list[str]:
    """Replace runs of number words by one digit token (step 6)."""
    out: list[str] = []
    i, n = 0, len(tokens)
    while i < n:
        tok = tokens[i]
        starts = _is_number_word(tok) or (tok == "a" and i + 1 < n and tokens[i + 1] in _SCALES)
        if not starts:
            out.append(tok)
            i += 1
            continue
        total, current, j = 0, 0, i
        while j < n:
            w = tokens[j]
            if w in NUMBER_WORDS and _continues(current, NUMBER_WORDS[w]):
                current += NUMBER_WORDS[w]
            elif w in _SCALES:
                current = max(current, 1) * _SCALES[w]
                if _SCALES[w] == 1000:
                    total, current = total + current, 0
            elif w == "a" and j == i:
                current = 1
            elif (
                w == "and"
                and j > i
                and tokens[j - 1] in _SCALES
                and j + 1 < n
                and tokens[j + 1] in NUMBER_WORDS
            ):
                pass
            else:
                break
            j += 1
        value: float = total + current
        # decimals: "twelve point five", "twelve point two five"
        if (
            j + 1 < n
            and tokens[j] == "point"
            and (tokens[j + 1] in NUMBER_WORDS and NUMBER_WORDS[tokens[j + 1]] < 10)
        ):
            digits = ""
            k = j + 1
            while k < n and tokens[k] in NUMBER_WORDS and NUMBER_WORDS[tokens[k]] < 10:
                digits += str(NUMBER_WORDS[tokens[k]])
                k += 1
            value = float(f"{int(value)}.{digits}")
            j = k
        lone_one = j == i + 1 and tok == "one"
        if lone_one and not (
            (out and out[-1] in _ONE_CONTEXT) or (j < n and tokens[j] in _UNIT_TOKENS)
        ):
            out.append(tok)
        else:
            out.append(_format(value))
        i = j
    return out


def _continues(current: int, word: int) -> bool:
    """Whether the number word of value ``word`` continues the number ``current`` said so far:
    after nothing or a hundred, any ("one hundred and five"); after a tens word, a unit
    ("twenty five"); else it starts another number ("thirty, twenty": two numbers, not 50)."""
    rest = current % 100
    return rest == 0 or (rest % 10 == 0 and rest >= 20 and word < 10)


def _digit_decimals(tokens: list[str]) -> list[str]:
    """Join ``12 point 5`` into ``12.5``."""
    out: list[str] = []
    i = 0
    while i < len(tokens):
        if (
            i + 2 < len(tokens)
            and tokens[i + 1] == "point"
            and tokens[i].isdigit()
            and tokens[i + 2].isdigit()
        ):
            out.append(f"{tokens[i]}.{tokens[i + 2]}")
            i += 3
        else:
            out.append(tokens[i])
            i += 1
    return out


def _signed(tokens: list[str]) -> list[str]:
    """Join ``minus 20`` into ``-20`` (a sign word before a number)."""
    out: list[str] = []
    for tok in tokens:
        if out and out[-1] in SIGN_WORDS and number_value(tok) is not None:
            out[-1] = tok[1:] if tok.startswith("-") else "-" + tok
        else:
            out.append(tok)
    return out


def _format(value: float) -> str:
    if isinstance(value, int):  # exact, however large ("a thousand thousand ...")
        return str(value)
    return str(int(value)) if value.is_integer() else repr(value)


class Normaliser:
    """Turns raw operator text into the token list the grammar matches.

    Parameters
    ----------
    vocabulary : iterable of str
        The words spelling correction may correct towards (the grammar's words and the
        domain lexicon). Words of two letters or fewer are never corrected.
    known : iterable of str
        Further words that are left as they are but never corrected towards (ordinary English
        words outside the grammar, :data:`apprentice.dialogue.lexicon.COMMON_WORDS`).
    """

    def __init__(self, vocabulary: Iterable[str], known: Iterable[str] = COMMON_WORDS):
        words = {w for w in vocabulary if isinstance(w, str) and w.isalpha()}
        if not words:
            raise ValueError("vocabulary must contain at least one alphabetic word")
        self._vocab = frozenset(words)
        self._known = self._vocab | frozenset(known) | SIGN_WORDS
        self._choices = sorted(words)
        self._long_choices = [w for w in self._choices if len(w) > 3]
        self._correct = lru_cache(maxsize=8192)(self._closest)

    @property
    def vocabulary(self) -> frozenset[str]:
        """The words spelling correction maps onto."""
        return self._vocab

    def _closest(self, word: str) -> str:
        if len(word) < 3 or not word.isalpha():
            return word
        max_edits = 1 if len(word) < 7 else 2
        # a three-letter word is only corrected towards a longer one ("glu" -> "glue", "hed" ->
        # "head"), never towards another three-letter word, which is likely a word of its own
        choices = self._choices if len(word) > 3 else self._long_choices
        best = process.extractOne(word, choices, scorer=OSA.distance, score_cutoff=max_edits)
        return best[0] if best is not None else word

    def correct(self, word: str) -> str:
        """``word`` itself if known, else its closest vocabulary word within the edit budget."""
        if word in self._known or "'" in word:
            return word
        return self._correct(word)

    def __call__(self, text: str) -> list[str]:
        """Normalised tokens of ``text`` (all seven steps)."""
        tokens = [self.correct(t) for t in self._verbs(tokenise(text))]
        joined = " ".join(tokens)
        for pattern, repl in _UNIT_PHRASES:
            joined = pattern.sub(repl, joined)
        tokens = _signed(_digit_decimals(_words_to_numbers(joined.split())))
        return [t for t in tokens if t not in FILLERS]

    def _verbs(self, tokens: list[str]) -> list[str]:
        """Each gerund right after a word of :data:`_GERUND_TAKERS` as its verb."""
        return [
            self._verb(t) if k and tokens[k - 1] in _GERUND_TAKERS else t
            for k, t in enumerate(tokens)
        ]

    def _verb(self, word: str) -> str:
        """The verb of the gerund ``word`` ("using" -> "use", "starting" -> "start",
        "stopping" -> "stop") if the vocabulary has it, else ``word``."""
        if not word.endswith("ing"):
            return word
        stem = word[:-3]
        doubled = stem[:-1] if len(stem) > 2 and stem[-1] == stem[-2] else stem
        return next((v for v in (stem + "e", stem, doubled) if v in self._vocab), word)
