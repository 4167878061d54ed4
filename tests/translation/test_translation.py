"""The translation unit with the real Apertium binary (Debian's apertium, apertium-eng-spa)."""

from __future__ import annotations

import os
import stat

import pytest

from apprentice.translation import (
    ApertiumTranslator,
    Glossary,
    TranslationError,
    Translator,
    make_translator,
    strip_unknown_marks,
    translator_name,
)


class _Reverse:
    """A second engine, to show that one plugs in by configuration (it reverses the words)."""

    def translate(self, text: str, source: str, target: str) -> list[str]:
        return [" ".join(reversed(text.split()))]


def reverse_factory() -> Translator:
    return _Reverse()


def test_apertium_translates_spanish_into_english():
    out = ApertiumTranslator().translate("el robot pega la cabeza", "es", "en")
    assert len(out) == 1 and "robot" in out[0] and "head" in out[0]


def test_apertium_translates_english_into_spanish():
    (out,) = ApertiumTranslator().translate("the rabbit is here", "en", "es")
    assert "conejo" in out


def test_a_missing_pair_is_named_with_its_package():
    with pytest.raises(TranslationError, match=r"spa-fra.*apertium-fra-spa"):
        ApertiumTranslator().translate("hola", "es", "fr")


def test_a_missing_binary_is_named(tmp_path):
    with pytest.raises(TranslationError, match="apt-get install apertium"):
        ApertiumTranslator(binary=str(tmp_path / "no-apertium")).translate("hola", "es", "en")


def test_a_hanging_engine_times_out(tmp_path):
    fake = tmp_path / "apertium"
    fake.write_text('#!/bin/sh\n[ "$1" = "-l" ] && { echo spa-eng; exit 0; }\nsleep 30\n')
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    engine = ApertiumTranslator(binary=str(fake), timeout_s=0.5)
    with pytest.raises(TranslationError, match=r"more than 0\.5 s"):
        engine.translate("hola", "es", "en")


def test_the_engine_is_chosen_by_configuration(tmp_path):
    assert isinstance(make_translator(home=tmp_path), ApertiumTranslator)
    (tmp_path / "config.toml").write_text(
        f'[translation]\nengine = "{__name__}:reverse_factory"\n', encoding="utf-8"
    )
    assert translator_name(home=tmp_path) == f"{__name__}:reverse_factory"
    assert make_translator(home=tmp_path).translate("a b c", "es", "en") == ["c b a"]
    assert isinstance(make_translator("apertium", home=tmp_path), ApertiumTranslator)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ("[translation\n", "not valid TOML"),
        ('[translation]\nengine = "nonsense"\n', "unknown translator 'nonsense'"),
        ('[translation]\nengine = "no_such_module:f"\n', "cannot be loaded"),
        ('[translation]\nengine = "os:getpid"\n', "has no translate"),
    ],
)
def test_a_bad_configuration_is_one_clear_error(tmp_path, config, message):
    (tmp_path / "config.toml").write_text(config, encoding="utf-8")
    with pytest.raises(TranslationError, match=message):
        make_translator(home=tmp_path)


def test_the_home_comes_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("APPRENTICE_HOME", os.fspath(tmp_path))
    (tmp_path / "config.toml").write_text('[translation]\nengine = "x:y"\n', encoding="utf-8")
    assert translator_name() == "x:y"


def test_unknown_word_marks_are_stripped_and_nothing_else():
    assert strip_unknown_marks("It #paste the *head to 40 *mm/*s") == "It paste the head to 40 mm/s"
    assert strip_unknown_marks("3*4 = 12, item #2") == "3*4 = 12, item #2"


def test_a_glossary_rewrites_before_and_after_in_order():
    g = Glossary(before=[(r"\bdetén\b", "stop")], after=[(r"by second", "per second")])
    assert g.prepare("Detén el robot") == "stop el robot"
    assert g.finish("*thirty millimetres by second") == "thirty millimetres per second"
