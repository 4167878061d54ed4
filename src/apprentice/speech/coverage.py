"""How much of what was said the NLU reads, counted over content words.

An operator says "okay could you glue the body of the duck for me": the rule that reads it
spans "glue the body" (the NLU's normaliser has dropped its fillers, "please", "now", "just"),
three of nine tokens, but the others carry no command the frame misses: "could you", "for me"
are politeness, and "the duck" is a slot value the frame holds. The *content coverage* counts
a token outside the rule's span against the reading only when it is *unexplained*: not one of
:data:`FUNCTION_WORDS` (pronouns, auxiliaries, determiners, prepositions, politeness, hedges),
not a slot value (a delexicalised ``<slot>`` token) or a noun naming the slot just before it
(:data:`SLOT_NOUNS`: "continuous mode"), and not a word of the template that
matched ("go ahead and run the job": ``run`` of "(execute | run | perform | carry out) ..."
where it matched ``run the job`` is explained; the words of the rule's *other* templates are
not, measured: "you go twenty millimetres per second" was read as a speed setting with the
``go`` of "go to {glue_type}"):

.. math:: c_{\\text{content}} = \\frac{n_{\\text{span}}}
          {n_{\\text{span}} + |\\{t \\notin \\text{span} : t \\text{ unexplained}\\}|}

Negations ("not", "no", "never"), numbers and every other word stay content words, so "do not
glue the bear" is not explained by "glue the bear". A frame read from slot words alone spans
nothing and covers nothing (0).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Collection, Sequence

#: Words that, outside a rule's span, carry no command: the politeness, hedging and grammar
#: around an order ("could you ... for me", "okay so ... a bit"). Not "want", "need", "like":
#: "i want to change task" is no order to switch the figurine (measured, development).
FUNCTION_WORDS: frozenset[str] = frozenset(
    """
    i you me we us it my your our this that these those there here
    can could would will shall should may might must do does did is are am was be been
    let a an the some any of for to on in at by from with using about and or so
    okay ok well oh hey yeah alright
    bit little lot time thing way
    """.split()
)


#: Nouns that name the kind of the slot value just before them ("continuous mode", "point glue",
#: "the bear figurine", "ten millimetre spacing"): they are explained by that slot, as the value
#: itself is. Without them a command with several slots was read as partial and refused ("glue
#: the outline at twenty millimetres per second in continuous mode", the station's spoken test).
SLOT_NOUNS: dict[str, frozenset[str]] = {
    "<glue_type>": frozenset({"mode", "glue", "gluing", "type", "style", "line", "pattern"}),
    "<part>": frozenset({"part"}),
    "<figurine>": frozenset({"figurine", "figure", "one"}),
    "<speed_mm_s>": frozenset({"speed"}),
    "<point_spacing_mm>": frozenset({"spacing", "apart", "gap"}),
    "<parameter>": frozenset(),
}


def _explained(tokens: Sequence[str], k: int, own: frozenset[str]) -> bool:
    """Whether token ``k`` outside the rule's span carries nothing the frame misses."""
    t = tokens[k]
    after_slot = k > 0 and t in SLOT_NOUNS.get(tokens[k - 1], frozenset())
    return t in FUNCTION_WORDS or t in own or t.startswith("<") or after_slot


@functools.lru_cache(maxsize=512)
def template_words(template: str) -> frozenset[str]:
    """The words of a rule's template (its slot placeholders ``{name}`` left out)."""
    return frozenset(re.findall(r"[a-z]+", re.sub(r"\{[a-z_]+\}", " ", template)))


def content_coverage(
    tokens: Sequence[str],
    spanned: Collection[int],
    own: frozenset[str] = frozenset(),
    framed: Collection[int] = (),
) -> float:
    """:math:`c_{\\text{content}}` of the module docstring, in [0, 1].

    Parameters
    ----------
    tokens : sequence of str
        The sentence's tokens as the rule matcher saw them (normalised, delexicalised).
    spanned : collection of int
        The indices of the tokens the reading's rules span
        (:attr:`apprentice.dialogue.nlu.parser.Analysis.explaining`; empty: none).
    own : frozenset of str
        The matched templates' words (:func:`template_words`).
    framed : collection of int
        The indices of the request frames around the order ("could you", "would you mind":
        :attr:`apprentice.dialogue.nlu.rules.Match.lead`): explained, but neither spanned
        nor counted against the reading, like function words.
    """
    n_span = len(spanned)
    if not n_span or not tokens:
        return 0.0
    outside = (k for k in range(len(tokens)) if k not in spanned and k not in framed)
    unexplained = sum(not _explained(tokens, k, own) for k in outside)
    return n_span / (n_span + unexplained)
