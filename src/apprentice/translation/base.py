"""What a translation engine is: text in one language, alternatives in another."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["TranslationError", "Translator"]


class TranslationError(RuntimeError):
    """The engine is missing, lacks the language pair, failed or took too long."""


@runtime_checkable
class Translator(Protocol):
    """A translation engine.

    Languages are ISO 639-1 codes (``"es"``, ``"en"``).
    """

    def translate(self, text: str, source: str, target: str) -> list[str]:
        """Translations of ``text``, best first (one when the engine gives no n-best).

        Raises
        ------
        TranslationError
            If the pair is not available or the engine fails.
        """
