"""Understanding another language through machine translation into English.

The operator's sentence goes through the language's domain glossary (``before``), the
:class:`~apprentice.translation.Translator`, the engine's marks stripped and the glossary's
``after`` rewrites, then the English :class:`~apprentice.dialogue.nlu.NLU`. The raw sentence's
translation (no glossary) is the second alternative, read only when the first is not understood;
every alternative the engine gives is tried in order.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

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
    glossary : Glossary, optional
        Replaces the language's glossary (an empty ``Glossary()``: raw machine translation).
    **kwargs
        Passed to :class:`~apprentice.dialogue.nlu.NLU`.
    """

    waits = True  # an Apertium run per line: 0.4 to 2 s

    def __init__(
        self,
        translator: Translator,
        language: str = "es",
        glossary: Glossary | None = None,
        **kwargs,
    ):
        if language not in GLOSSARIES:
            raise ValueError(
                f"no glossary for language {language!r}; known: {', '.join(GLOSSARIES)}"
            )
        super().__init__(**kwargs)
        self.translator = translator
        self.language = language
        self.glossary = GLOSSARIES[language] if glossary is None else glossary

    def english(self, text: str) -> Iterator[str]:
        """The English alternatives of ``text``, best first, translated as they are asked for:
        the glossary's, then the raw sentence's (duplicates skipped).

        Raises
        ------
        TranslationError
            If the engine fails.
        """
        seen = set()
        for source, glossed in ((self.glossary.prepare(text), True), (text, False)):
            for translation in self.translator.translate(source, self.language, "en"):
                english = (
                    self.glossary.finish(translation)
                    if glossed
                    else (self.glossary.finish(strip_unknown_marks(translation)))
                )
                if english and english not in seen:
                    seen.add(english)
                    yield english

    def analyse(self, text: str) -> Analysis:
        """Translate, then parse the first alternative understood (``text`` keeps the original).

        A failing engine is logged and gives the frame of an empty (not understood) sentence:
        one bad translation never stops the NLU's unit.
        """
        if not isinstance(text, str):
            raise TypeError(f"text must be a str, got {type(text).__name__}")
        best: Analysis | None = None
        try:
            for english in self.english(text):
                analysis = super().analyse(english)
                intent = analysis.frame.intent if analysis.frame is not None else "unknown"
                log.debug("%s %r -> %r -> %s", self.language, text, english, intent)
                if best is None:
                    best = analysis
                if intent != "unknown":
                    best = analysis
                    break
        except TranslationError as exc:
            log.error("translation failed, %r not understood: %s", text, exc)
        if best is None:
            best = super().analyse("")
        best.translation, best.text = best.text, text
        return best
