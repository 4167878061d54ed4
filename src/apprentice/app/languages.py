"""The operator's language on the command line: ``--lang`` and ``--translator``, shared by the
commands that understand or speak (``apprentice nlu``, ``chat``, ``say``)."""

from __future__ import annotations

import argparse

from apprentice.dialogue.nlu import NLU

__all__ = [
    "LANGUAGE_CHOICES",
    "add_language_arguments",
    "operator_nlg",
    "operator_nlu",
    "translator",
]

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

    return TranslatingNLU(translator(args, args.lang, "en"), args.lang, **kwargs)


def operator_nlg(args: argparse.Namespace, seed: int = 0):
    """The NLG speaking ``args.lang``: None for English (the session's own), else a
    :class:`~apprentice.dialogue.nlg_localised.LocalisedNLG`."""
    if args.lang == "en":
        return None
    from apprentice.dialogue.nlg_localised import LocalisedNLG

    return LocalisedNLG(translator(args, "en", args.lang), args.lang, seed=seed)


def translator(args: argparse.Namespace, source: str, target: str):
    """The configured translator, its ``source`` -> ``target`` pair checked when it is Apertium
    (a missing pair is said at once, not at the first sentence)."""
    from apprentice.translation import ApertiumTranslator, make_translator

    engine = make_translator(getattr(args, "translator", None))
    if isinstance(engine, ApertiumTranslator):
        engine.pair(source, target)
    return engine
