"""The operator's language on the command line: ``--lang`` and ``--translator``, shared by the
commands that understand or speak (``apprentice nlu``, ``chat``, ``say``, ``station``).

:class:`OperatorLanguage` gathers what a front end needs for one language -- the NLU, the NLG,
the robot's espeak-ng voice and whether spoken input can be recognised -- so that a front end
takes the language through one parameter.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the dialogue is loaded when a command runs, not for its --help
    from apprentice.dialogue.nlu import NLU
    from apprentice.speech.tts import Synthesiser

__all__ = [
    "LANGUAGE_CHOICES",
    "LANGUAGE_NAMES",
    "RECOGNISED",
    "VOICES",
    "OperatorLanguage",
    "add_language_arguments",
    "no_recogniser",
    "operator_language",
    "operator_nlg",
    "operator_nlu",
    "robot_synthesiser",
    "translator",
]

#: operator languages: English, and those understood through translation
LANGUAGE_CHOICES = ("en", "es")
#: espeak-ng's voice for each language the apprentice speaks
VOICES = {"en": "en-us", "es": "es"}
#: the languages a shipped recogniser understands (Whisper tiny.en and pocketsphinx: English)
RECOGNISED = frozenset({"en"})
#: the languages' names, for messages
LANGUAGE_NAMES = {"en": "English", "es": "Spanish"}


def no_recogniser(lang: str) -> str:
    """Why spoken input in ``lang`` is not taken, in one sentence."""
    name = LANGUAGE_NAMES[lang]
    return (
        f"spoken {name} input needs a {name} recogniser, and none is available offline here; "
        "see docs/languages.md"
    )


def robot_synthesiser(lang: str, speed: int = 160) -> Synthesiser:
    """espeak-ng speaking ``lang`` with its voice of :data:`VOICES`."""
    from apprentice.speech.tts import Synthesiser, Voice

    return Synthesiser(Voice(VOICES[lang], speed=speed))


@dataclass(frozen=True)
class OperatorLanguage:
    """What a front end needs to serve an operator in one language.

    Attributes
    ----------
    code : str
        A key of :data:`VOICES` ("en", "es").
    nlu, nlg : NLU, LocalisedNLG or None
        For the session (:class:`~apprentice.app.session.SessionConfig`); None: English.
    """

    code: str
    nlu: NLU | None = None
    nlg: Any = None

    @property
    def recognised(self) -> bool:
        """Whether spoken input in this language can be recognised here."""
        return self.code in RECOGNISED

    def synthesiser(self) -> Synthesiser:
        """The robot's voice in this language (:func:`robot_synthesiser`)."""
        return robot_synthesiser(self.code)


def operator_language(args: argparse.Namespace) -> OperatorLanguage:
    """The :class:`OperatorLanguage` of ``args.lang`` (with ``args.translator``, ``args.seed``).

    Raises
    ------
    TranslationError
        If the translator cannot be built or lacks the language pair.
    """
    seed = getattr(args, "seed", 0)
    nlu = operator_nlu(args) if args.lang != "en" else None
    return OperatorLanguage(args.lang, nlu, operator_nlg(args, seed=seed))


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
    from apprentice.dialogue.nlu import NLU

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
