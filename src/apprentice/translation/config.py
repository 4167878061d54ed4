"""Which translation engine: by name, from the command line or ``$APPRENTICE_HOME/config.toml``.

An engine is named ``apertium`` (the built-in :class:`ApertiumTranslator`) or
``module.path:factory``, a callable of no argument returning a
:class:`~apprentice.translation.base.Translator`: another engine plugs in without a change here.
``config.toml``::

    [translation]
    engine = "apertium"        # or "mypackage.mt:make_translator"
    timeout_s = 20
"""

from __future__ import annotations

import importlib
import tomllib
from pathlib import Path

from apprentice.home import default_home
from apprentice.translation.apertium import ApertiumTranslator
from apprentice.translation.base import TranslationError, Translator

__all__ = ["make_translator", "translator_name"]


def _settings(home: Path | None = None) -> dict:
    path = (home or default_home()) / "config.toml"
    if not path.exists():
        return {}
    try:
        settings = tomllib.loads(path.read_text(encoding="utf-8")).get("translation", {})
    except tomllib.TOMLDecodeError as exc:
        raise TranslationError(f"{path}: not valid TOML ({exc})") from exc
    if not isinstance(settings, dict):
        raise TranslationError(f"{path}: [translation] must be a table")
    return settings


def translator_name(name: str | None = None, home: Path | None = None) -> str:
    """The engine's name: ``name`` if given, else the configuration's, else ``"apertium"``."""
    return name or str(_settings(home).get("engine", "apertium"))


def make_translator(name: str | None = None, home: Path | None = None) -> Translator:
    """Build the configured translator.

    Raises
    ------
    TranslationError
        If the name is neither ``apertium`` nor an importable ``module:factory``, or the
        factory's result is not a :class:`Translator`.
    """
    settings = _settings(home)
    engine = name or str(settings.get("engine", "apertium"))
    if engine == "apertium":
        return ApertiumTranslator(timeout_s=float(settings.get("timeout_s", 20.0)))
    module_name, _, attribute = engine.partition(":")
    if not attribute:
        raise TranslationError(
            f"unknown translator {engine!r}: use 'apertium' or 'module.path:factory'"
        )
    try:
        factory = getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as exc:
        raise TranslationError(f"translator {engine!r} cannot be loaded ({exc})") from exc
    translator = factory()
    if not isinstance(translator, Translator):
        raise TranslationError(f"translator {engine!r} has no translate(text, source, target)")
    return translator
