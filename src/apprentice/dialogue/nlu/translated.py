"""Understanding another language through machine translation into English.

The operator's sentence goes through the language's domain glossary (``before``), the
:class:`~apprentice.translation.Translator`, the engine's marks stripped and the glossary's
``after`` rewrites, then the English :class:`~apprentice.dialogue.nlu.NLU`. The raw sentence's
translation (no glossary) is the second alternative, read only when the first is not understood;
every alternative the engine gives is tried in order.
"""

from __future__ import annotations

import logging

from apprentice.dialogue.glossary_es import SPANISH
from apprentice.dialogue.nlu.parser import NLU, Analysis
from apprentice.translation import Glossary, TranslationError, Translator, strip_unknown_marks

__all__ = ["GLOSSARIES", "LANGUAGES", "TranslatingNLU"]

log = logging.getLogger(__name__)

#: the domain glossary of each language the apprentice understands through translation
GLOSSARIES: dict[str, Glossary] = {"es": SPANISH}
#: the operator languages: English directly, the others through translation
LANGUAGES = ("en", *GLOSSARIES)


class TranslatingNLU(NLU):
    """The English NLU behind a translator.

    Parameters
    ----------
    translator : Translator
        The engine (``translate(text, source, target) -> alternatives``).
    language : str
        The operator's language, a key of :data:`GLOSSARIES`.
    **kwargs
        Passed to :class:`~apprentice.dialogue.nlu.NLU`.
    """

    def __init__(self, translator: Translator, language: str = "es", **kwargs):
        if language not in GLOSSARIES:
            raise ValueError(
                f"no glossary for language {language!r}; known: {', '.join(GLOSSARIES)}"
            )
        super().__init__(**kwargs)
        self.translator = translator
        self.language = language
        self.glossary = GLOSSARIES[language]

    def english(self, text: str) -> list[str]:
        """The English alternatives of ``text``, best first (duplicates removed).

        Raises
        ------
        TranslationError
            If the engine fails.
        """
        prepared = self.translator.translate(self.glossary.prepare(text), self.language, "en")
        raw = self.translator.translate(text, self.language, "en")
        english = [self.glossary.finish(t) for t in prepared]
        english += [self.glossary.finish(strip_unknown_marks(t)) for t in raw]
        return list(dict.fromkeys(e for e in english if e))

    def analyse(self, text: str) -> Analysis:
        """Translate, then parse the first alternative understood (``text`` keeps the original).

        A failing engine is logged and gives the frame of an empty (not understood) sentence:
        one bad translation never stops the NLU's unit.
        """
        if not isinstance(text, str):
            raise TypeError(f"text must be a str, got {type(text).__name__}")
        try:
            alternatives = self.english(text)
        except TranslationError as exc:
            log.error("translation failed, %r not understood: %s", text, exc)
            alternatives = []
        best: Analysis | None = None
        for english in alternatives or [""]:
            analysis = super().analyse(english)
            log.debug("%s %r -> %r -> %s", self.language, text, english, analysis.frame.intent)
            if best is None or (best.frame.intent == "unknown" != analysis.frame.intent):
                best = analysis
            if best.frame.intent != "unknown":
                break
        best.translation, best.text = best.text, text
        return best
