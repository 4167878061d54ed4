"""The Spanish operator end to end, with the real Apertium (spa-eng, eng-spa) and espeak-ng."""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import time
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from apprentice.app.commands import chat, nlu, say
from apprentice.app.languages import robot_synthesiser
from apprentice.bus import Bus
from apprentice.dialogue.frame import FRAME_TOPIC
from apprentice.dialogue.nlg_localised import LocalisedNLG
from apprentice.dialogue.nlu.evaluation import evaluate, load_labelled
from apprentice.dialogue.nlu.translated import TranslatingNLU
from apprentice.dialogue.nlu_unit import NLUUnit
from apprentice.messages import Utterance, topics
from apprentice.translation import ApertiumTranslator
from tests.loop_pauses import LoopPauses

DEV = Path(__file__).parent / "dev_es.jsonl"


def _args(module, argv):
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return parser.parse_args(argv)


@pytest.fixture(scope="module")
def spanish():
    return TranslatingNLU(ApertiumTranslator(), "es")


def test_the_issue_sentence_gives_the_english_frame(capsys):
    sentence = "pega la cabeza a treinta milímetros por segundo"
    assert nlu.run(_args(nlu, ["--lang", "es", sentence])) == 0
    spanish_frame = json.loads(capsys.readouterr().out)
    assert nlu.run(_args(nlu, ["glue the head at thirty millimetres per second"])) == 0
    assert spanish_frame == json.loads(capsys.readouterr().out)
    assert spanish_frame == {"intent": "execute", "slots": {"part": "head", "speed_mm_s": 30.0}}


def test_explain_shows_the_translation(capsys):
    assert nlu.run(_args(nlu, ["--lang", "es", "--explain", "detén el robot"])) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["intent"] == "stop" and "stop" in out["translation"].lower()


def test_a_bad_translator_is_one_line(capsys):
    assert nlu.run(_args(nlu, ["--lang", "es", "--translator", "nonsense", "hola"])) == 2
    err = capsys.readouterr().err
    assert err.startswith("apprentice nlu: unknown translator") and "Traceback" not in err


@pytest.mark.parametrize(
    ("text", "intent"),
    [
        ("detén el robot", "stop"),
        ("¡para ya!", "stop"),
        ("para el robot", "stop"),
        # "para" is also "for": not a stop in the middle of a question
        ("¿qué velocidad me recomiendas para el cuerpo?", "ask_recommendation"),
        ("cambia al pato", "switch_task"),
        ("vuelve a enseñar la cabeza", "adapt"),
    ],
)
def test_domain_words_survive_the_translation(spanish, text, intent):
    assert spanish.parse(text).intent == intent


def test_a_failing_engine_is_not_understood_rather_than_a_crash(tmp_path):
    broken = TranslatingNLU(ApertiumTranslator(binary=str(tmp_path / "none")), "es")
    assert broken.parse("pega la cabeza").intent == "unknown"


def test_an_unknown_language_is_refused():
    with pytest.raises(ValueError, match="no glossary for language 'xx'"):
        TranslatingNLU(ApertiumTranslator(), "xx")


@pytest.mark.slow
def test_the_development_set_stays_understood(spanish):
    """The set the glossary was tuned on (never the blind set: that is scored by the bench)."""
    score = evaluate(spanish, load_labelled(DEV))
    assert score.intent_accuracy >= 0.9, score.errors


def test_spanish_sentences_from_templates_and_from_translation(tmp_path):
    nlg = LocalisedNLG(ApertiumTranslator(), "es", seed=0)
    assert nlg.ask_for("part", ["head", "body"]).endswith(": la cabeza o el cuerpo?")
    assert nlg.learned("glue_figurine_one", 40).startswith("He aprendido a pegar el oso")
    # an English piece (a skill's error message) goes through Apertium eng-spa
    assert nlg.error("the path is too short").startswith("Algo ha fallado: ")
    assert "path" not in nlg.error("the path is too short")
    assert nlg.translate("the head") == "la cabeza"  # not "la jefa": the output glossary
    english = LocalisedNLG(ApertiumTranslator(binary=str(tmp_path / "none")), "es")
    assert english.error("the path is too short") == "Algo ha fallado: the path is too short"


def test_chat_in_spanish(tmp_path, capsys):
    script = tmp_path / "es.txt"
    script.write_text("hola\nel oso\npara\nadiós\n", encoding="utf-8")
    argv = ["--lang", "es", "--memory", "--script", str(script), "--time-scale", "0"]
    assert chat.run(_args(chat, [*argv, "--models", str(tmp_path / "models")])) == 0
    out = capsys.readouterr().out
    assert "robot: ¡Hola!" in out and "robot: Vale, el oso." in out
    assert "adiós" in out.splitlines()[-1].lower()


@pytest.mark.parametrize("option", ["--microphone", "--recogniser=whisper"])
def test_spoken_spanish_input_is_refused_with_the_reason(option, capsys):
    assert chat.run(_args(chat, ["--lang", "es", "--speech", option])) == 2
    err = capsys.readouterr().err
    assert "needs a Spanish recogniser, and none is available offline" in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_the_spoken_spanish_chat_speaks_spanish_and_takes_typed_lines(
    tmp_path, monkeypatch, capsys
):
    from apprentice.speech import chat_io

    monkeypatch.setattr(chat_io, "available", lambda kind: False)  # WAV files, not the device
    monkeypatch.setenv(chat_io.OUT_ENV, str(tmp_path / "voice"))
    monkeypatch.setattr("sys.stdin", io.StringIO("hola\nadiós\n"))
    argv = ["--lang", "es", "--speech", "--memory", "--models", str(tmp_path / "models")]
    assert chat.run(_args(chat, [*argv, "--time-scale", "0"])) == 0
    notice, greeting, *said = capsys.readouterr().out.splitlines()
    assert notice.startswith("(spoken Spanish input needs a Spanish recogniser")
    assert "Type your lines" in notice
    assert said[:2] == ["robot: ¡Hola!", "robot: ¿Pegamos hoy el oso o el conejo?"]
    wavs = sorted((tmp_path / "voice").glob("robot-*.wav"))
    assert len(wavs) == 1 + len(said)  # every sentence spoken
    spoken, _ = sf.read(wavs[0], dtype="float32")
    for voice, same in (("es", True), ("en", False)):
        expected, _ = robot_synthesiser(voice).synthesise(greeting.removeprefix("robot: "))
        assert (spoken.shape == expected.shape and np.allclose(spoken, expected)) is same


def test_say_speaks_spanish(tmp_path):
    out = tmp_path / "es.wav"
    assert say.run(_args(say, ["--lang", "es", "Me he parado.", "--out", str(out)])) == 0
    assert sf.info(out).duration > 0.3


def test_a_translated_line_does_not_hold_up_the_bus_loop():
    """Apertium takes 0.4 to 2 s a line: the NLU unit waits for it in a worker thread, so that
    the loop (a STOP from the station among it) goes on meanwhile."""

    async def run():
        bus = Bus()
        await bus.start()
        unit = NLUUnit(bus, TranslatingNLU(ApertiumTranslator(), "es"))
        await unit.start()
        frames = bus.subscribe(FRAME_TOPIC, name="frames")
        async with LoopPauses() as pauses:
            start = time.monotonic()
            bus.publish(topics.UTTERANCE, Utterance(text="pega la cabeza", source="test"))
            await asyncio.sleep(0.05)
            busy = unit.pending  # counted while it is parsed (the chat's settle waits for it)
            delivery = await asyncio.wait_for(frames.get(), 60)
            took = time.monotonic() - start
        await unit.stop()
        await bus.stop()
        return delivery.message, took, pauses.longest, busy

    frame, took, gap, busy = asyncio.run(run())
    assert frame.intent == "execute" and frame.slots["part"] == "head"
    assert busy == 1
    assert gap < 0.25 < took or gap < took / 4, (gap, took)
