"""Machine translation, pluggable: a :class:`Translator` protocol, Apertium as its first engine.

:func:`make_translator` builds the engine named by configuration (``--translator``, else
``$APPRENTICE_HOME/config.toml``'s ``[translation] engine``, else ``"apertium"``). A domain
:class:`~apprentice.translation.glossary.Glossary` is applied around the engine's output by the
callers that need one (the dialogue's Spanish NLU).
"""

from apprentice.translation.apertium import ApertiumTranslator
from apprentice.translation.base import TranslationError, Translator
from apprentice.translation.config import make_translator, translator_name
from apprentice.translation.glossary import Glossary, strip_unknown_marks

__all__ = [
    "ApertiumTranslator",
    "Glossary",
    "TranslationError",
    "Translator",
    "make_translator",
    "strip_unknown_marks",
    "translator_name",
]
