"""The operator's language on the command line: ``--lang`` and ``--translator``, shared by the
commands that understand or speak (``apprentice nlu``, ``chat``, ``say``)."""

from __future__ import annotations

import argparse

from apprentice.dialogue.nlu import NLU

__all__ = ["LANGUAGE_CHOICES", "add_language_arguments", "operator_nlu"]

#: operator languages: English, and those understood through translation
LANGUAGE_CHOICES = ("en", "es")


def add_language_arguments(parser: argparse.ArgumentParser, translator: bool = True) -> None:
    """Add ``--lang`` (and ``--translator``) to a command's parser."""
    parser.add_argument(
        "--lang",
        choices=LANGUAGE_CHOICES,
        default="en",
        help="the operator's language (default en); es: Spanish, machine-translated into "
        "English with a domain glossary before it is understood",
    )
    if translator:
        parser.add_argument(
            "--translator",
            metavar="ENGINE",
            help="translation engine: 'apertium' (default) or 'module.path:factory'; default "
            "from $APPRENTICE_HOME/config.toml [translation] engine",
        )


def operator_nlu(args: argparse.Namespace, **kwargs) -> NLU:
    """The NLU for ``args.lang``: the English one, or the English one behind the translator.

    Raises
    ------
    TranslationError
        If the translator cannot be built or lacks the language pair.
    """
    if args.lang == "en":
        return NLU(**kwargs)
    from apprentice.dialogue.nlu.translated import TranslatingNLU
    from apprentice.translation import ApertiumTranslator, make_translator

    translator = make_translator(getattr(args, "translator", None))
    if isinstance(translator, ApertiumTranslator):
        translator.pair(args.lang, "en")  # a missing pair is said now, not at the first line
    return TranslatingNLU(translator, args.lang, **kwargs)
