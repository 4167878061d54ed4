"""The NLG in another language: hand-written templates, machine translation for English pieces.

:class:`LocalisedNLG` answers every method of :class:`~apprentice.dialogue.nlg.NLG` with the
language's template (:class:`~apprentice.dialogue.nlg_es.SpanishTemplates` has one for every
sentence; ``tests/dialogue/test_spanish_nlg.py`` fails when a new English sentence has none).
The :class:`~apprentice.translation.Translator` (Apertium's eng-spa) translates only the
English pieces a template is handed (:data:`~apprentice.dialogue.nlg_es.TRANSLATED_PIECES`:
error messages, alarms, ...) and, as a last resort logged as a warning, the whole English
sentence of a method without a template. A failing translation falls back to the English
text, logged: the operator always hears something.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable

from apprentice.dialogue.nlg import NLG
from apprentice.dialogue.nlg_es import SpanishTemplates
from apprentice.translation import TranslationError, Translator

__all__ = ["TEMPLATES", "LocalisedNLG"]

log = logging.getLogger(__name__)

#: hand-written templates of each language
TEMPLATES: dict[str, Callable[..., SpanishTemplates]] = {"es": SpanishTemplates}


class LocalisedNLG:
    """An :class:`~apprentice.dialogue.nlg.NLG` speaking ``language``.

    Parameters
    ----------
    translator : Translator
        English -> ``language`` for the sentences without a template.
    language : str
        A key of :data:`TEMPLATES`.
    seed : int or None
        Seed of the paraphrases (English and templates).
    """

    def __init__(self, translator: Translator, language: str = "es", seed: int | None = 0):
        if language not in TEMPLATES:
            raise ValueError(
                f"no templates for language {language!r}; known: {', '.join(TEMPLATES)}"
            )
        self.english = NLG(seed=seed)
        self.translator = translator
        self.language = language
        self.templates = TEMPLATES[language](seed=seed, translate=self.translate)

    @functools.lru_cache(maxsize=512)  # noqa: B019 - one NLG per session, sentences repeat
    def translate(self, text: str) -> str:
        """``text`` (English) in the NLG's language; the English itself if the engine fails."""
        glossary = self.templates.glossary
        try:
            (best, *_) = self.translator.translate(glossary.prepare(text), "en", self.language)
            return glossary.finish(best)
        except TranslationError as exc:
            log.error("translation of %r failed, said in English: %s", text, exc)
            return text

    def __getattr__(self, name: str):
        own = getattr(self.templates, name, None)
        if own is not None and not name.startswith("_"):
            return own
        attribute = getattr(self.english, name)
        if not callable(attribute):
            return attribute
        log.warning("no %s template for NLG.%s: its English is machine-translated", self.language,
                    name)  # fmt: skip

        @functools.wraps(attribute)
        def translated(*args, **kwargs):
            out = attribute(*args, **kwargs)
            return self.translate(out) if isinstance(out, str) else out

        return translated
