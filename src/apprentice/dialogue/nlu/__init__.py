"""Natural-language understanding of the operator's typed or recognised words.

Pipeline: :mod:`.normalise` (numbers, units, abbreviations, spelling) -> :mod:`.entities` (slot
values, delexicalisation) -> :mod:`.rules` over the grammar in :mod:`.grammar` -> the naive Bayes
fallback in :mod:`.classifier` for what the grammar misses.
"""

from apprentice.dialogue.nlu.grammar import INTENTS, RULES, Rule
from apprentice.dialogue.nlu.parser import NLU, Analysis, default_nlu, parse

__all__ = ["INTENTS", "NLU", "RULES", "Analysis", "Rule", "default_nlu", "parse"]
