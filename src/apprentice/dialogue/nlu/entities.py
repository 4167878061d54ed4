"""Slot recognition on normalised tokens, independent of the sentence's construction.

:func:`extract` finds the slot values of an utterance wherever they are, replaces each one by a
placeholder token (``<speed_mm_s>``, ``<part>``, ...) so that the grammar only has to describe the
words around them, and returns the values. The slot vocabulary is the one of
:class:`apprentice.messages.TaskParameters`:

==================== ===============================================================================
slot                 value
==================== ===============================================================================
``speed_mm_s``       float, mm/s (``30 mm/s``, ``3 cm/s``, ``speed 30``, ``at 30``)
``point_spacing_mm`` float, mm (``5 mm apart``, ``every 5 mm``, ``spacing of 5``)
``glue_type``        ``"continuous"`` or ``"point"``
``part``             ``"outline"``, ``"head"``, ``"body"``
``figurine``         ``"figurine_one"`` ... (``figurine 2``, ``the second figurine``, ``the bear``,
                     and every workpiece of the :class:`~apprentice.dialogue.vocabulary.Vocabulary`)
``parameter``        the parameter a question is about (``speed_mm_s``, ``glue_type``, ...)
``number``           a bare number no other slot claims (the answer to "what speed?")
==================== ===============================================================================

A number that cannot be its slot's value (infinite, zero, negative, outside the range of
:data:`apprentice.dialogue.quantities.QUANTITIES`) is never a slot value: it is replaced by its
placeholder like any other, and returned as a :class:`~apprentice.dialogue.quantities.Refusal`, so
that the manager can say what it heard and why it cannot use it.

A value right after a negation (``not``, ``instead of``, ``rather than``) is recognised but left out
of the slots, and when a slot is given twice the later value wins: "not continuous, point" and
"continuous, no, point" both mean point.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from apprentice.dialogue.lexicon import FIGURINE_NOUNS, LENGTH_UNITS, ORDINALS, SPEED_UNITS
from apprentice.dialogue.nlu.normalise import number_value
from apprentice.dialogue.quantities import QUANTITIES, Refusal
from apprentice.dialogue.vocabulary import Vocabulary

__all__ = ["VALUE_SLOTS", "extract"]

#: slots that carry a task parameter value (``parameter`` and ``number`` are not among them)
VALUE_SLOTS: tuple[str, ...] = ("speed_mm_s", "point_spacing_mm", "glue_type", "part", "figurine")

#: the slots whose value is a number said with or without its unit
_NUMBER_SLOTS = frozenset({"speed_mm_s", "point_spacing_mm"})
_SPEED_UNIT_TOKENS = {f"{u}/s": f for u, f in SPEED_UNITS.items()} | {"mm/min": 1.0 / 60.0}
_SPEED_WORDS = frozenset({"speed", "velocity", "pace", "at", "fast", "feed"})
_SPACING_WORDS = frozenset(
    {
        "spacing",
        "every",
        "apart",
        "distance",
        "gap",
        "gaps",
        "interval",
        "intervals",
        "spaced",
        "between",
        "pitch",
        "separation",
    }
)
_CONNECTORS = frozenset(
    {
        "of",
        "to",
        "at",
        "is",
        "be",
        "should",
        "equal",
        "set",
        "by",
        "around",
        "about",
        "with",
        "a",
        "the",
        "rate",
        "=",
        "on",
        "up",
        "down",
    }
)
#: words after which a bare number replaces the number said before it, in its slot: "set the
#: speed to forty, sorry, fourteen"; "at thirty, make that twenty"
_SELF_CORRECTIONS = frozenset({"no", "sorry", "mean", "meant", "actually", "rather", "that"})
_NEGATIONS = frozenset({"not", "never", "except", "without"})
_WHOLE = frozenset({"whole", "entire", "complete", "full"})
_NEGATING_PAIRS = frozenset({("instead", "of"), ("rather", "than")})
_NEG_SKIP = frozenset({"the", "a", "at", "in", "use", "using", "with", "glue"})


@cache
def _default_vocabulary() -> Vocabulary:
    return Vocabulary.default()


def _previous_word(tokens: list[str], i: int) -> str | None:
    """The closest token before ``i`` that is not a connector word."""
    j = i - 1
    while j >= 0 and tokens[j] in _CONNECTORS:
        j -= 1
    return tokens[j] if j >= 0 else None


def _negated(tokens: list[str], i: int) -> bool:
    j = i - 1
    while j >= 0 and tokens[j] in _NEG_SKIP and i - j <= 3:
        j -= 1
    return j >= 0 and (tokens[j] in _NEGATIONS or tuple(tokens[j - 1 : j + 1]) in _NEGATING_PAIRS)


def _number_slot(tokens: list[str], i: int, value: float) -> tuple[str, float, int]:
    """Slot, value (in the slot's unit) and span of the number at ``i``."""
    nxt = tokens[i + 1] if i + 1 < len(tokens) else None
    if nxt in _SPEED_UNIT_TOKENS:
        return "speed_mm_s", value * _SPEED_UNIT_TOKENS[nxt], 2
    before = set(tokens[max(0, i - 3) : i])
    if nxt in LENGTH_UNITS:
        after = set(tokens[i + 2 : i + 4])
        if after & _SPACING_WORDS or before & _SPACING_WORDS or not before & _SPEED_WORDS:
            return "point_spacing_mm", value * LENGTH_UNITS[nxt], 2
        return "speed_mm_s", value * LENGTH_UNITS[nxt], 2
    prev = _previous_word(tokens, i)
    if prev in _SPEED_WORDS or (i > 0 and tokens[i - 1] == "at" and prev not in _SPACING_WORDS):
        return "speed_mm_s", value, 1
    if prev in _SPACING_WORDS:
        return "point_spacing_mm", value, 1
    return "number", value, 1


def extract(
    tokens: list[str], vocabulary: Vocabulary | None = None
) -> tuple[list[str], dict[str, object], list[Refusal]]:
    """Find the slot values in ``tokens``.

    Parameters
    ----------
    tokens : list of str
        Output of :class:`apprentice.dialogue.nlu.normalise.Normaliser`.
    vocabulary : Vocabulary, optional
        The slot phrases and figurine numbers (:meth:`Vocabulary.default` if not given).

    Returns
    -------
    delexicalised : list of str
        ``tokens`` with every recognised value replaced by ``<slot>``.
    slots : dict
        Slot name -> canonical value (floats rounded to 0.01, each within its range).
    refused : list of Refusal
        The numbers heard that cannot be used, at most one per slot (the later wins, as for
        slots: a valid value said after a refused one replaces it, and the other way round).
    """
    vocab = vocabulary or _default_vocabulary()
    phrases, longest, figurine_value = vocab.phrases, vocab.longest_phrase, vocab.figurine_value
    out: list[str] = []
    slots: dict[str, object] = {}
    refused: dict[str, Refusal] = {}
    named: list[str] = []
    i, n = 0, len(tokens)
    while i < n:
        tok = tokens[i]
        slot: str | None = None
        value: Any = None  # a number, or a slot word's value
        span = 1
        value_num = number_value(tok)
        refusal = None
        if value_num is not None:
            slot, value, span = _number_slot(tokens, i, value_num)
            if slot == "number" and i > 0 and tokens[i - 1] in _SELF_CORRECTIONS:
                slot = next((s for s in reversed(slots) if s in _NUMBER_SLOTS), slot)
            if not QUANTITIES[slot].admits(value):
                unit = tokens[i + 1] if span == 2 else None
                finite = value_num if math.isfinite(value_num) else None
                refusal = Refusal(slot, finite, unit)
        elif tok in FIGURINE_NOUNS and i + 1 < n:
            k = i + 2 if tokens[i + 1] == "number" and i + 2 < n else i + 1
            num = number_value(tokens[k]) if tokens[k] != "one" else 1.0
            if num is not None and figurine_value(num):
                slot, value, span = "figurine", figurine_value(num), k - i + 1
        elif tok in ORDINALS and i + 1 < n and tokens[i + 1] in FIGURINE_NOUNS:
            slot, value, span = "figurine", figurine_value(ORDINALS[tok]), 2
        if slot is None:
            for length in range(min(longest, n - i), 0, -1):
                hit = phrases.get(tuple(tokens[i : i + length]))
                if hit is not None:
                    (slot, value), span = hit, length
                    break
        if slot is None or value is None:
            out.append(tok)
            i += 1
            continue
        out.append(f"<{slot}>")
        if _negated(tokens, i):
            pass
        elif refusal is not None:
            slots.pop(slot, None)
            refused[slot] = refusal
        else:
            slots.pop(slot, None)  # the later value wins, and keeps its place at the end
            refused.pop(slot, None)
            slots[slot] = round(value, 2) if isinstance(value, float) else value
            if slot == "figurine":
                named.append(str(value))
                if i > 0 and tokens[i - 1] in _WHOLE and "part" not in slots:
                    slots["part"] = "outline"  # "glue the whole rabbit": all of its outline
        i += span
    parameter = slots.get("parameter")
    if parameter is not None and parameter in slots:
        del slots["parameter"]
    if "number" in slots and any(s in slots for s in ("speed_mm_s", "point_spacing_mm")):
        del slots["number"]
    if len(named) > 1:
        slots["figurines"] = named
    return out, slots, list(refused.values())
