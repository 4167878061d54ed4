"""A spoken gluing session: recordings by voices never used in training are recognised,
corrected and understood, the dialogue runs the gluing task, and the robot answers in WAV files."""

from __future__ import annotations

import argparse
import asyncio
import io

import numpy as np
import pytest

from apprentice.app.commands import chat as chat_command
from apprentice.app.session import Session, SessionConfig
from apprentice.speech.chat_io import OUT_ENV, SpeechInput, SpeechOutput
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.tts import Voice, write_wav
from apprentice.speech.voices import TEST_VOICES, Speaker, render

from .chat_process import assert_in_order

#: The operator's side of the session, in the words of the operator sentences.
SPOKEN_SCRIPT = [
    "hello",
    "take the bear",
    "glue the head",
    "use point glue",
    "points five millimetres apart",
    "set the speed to twenty five millimetres per second",
    "start teaching mode",
    "stop teaching",
    "yes",
    "yes",
    "reteach the head",
    "stop teaching",
    "yes",
    "yes",
    "that is all",
]


#: What the robot says on the way through the session, in this order.
GLUING_STEPS = (
    "Teaching mode is on",
    "I have learned to glue the bear",
    "Show me the head again",
    "I have re-learned the head",
    "Goodbye",
)


@pytest.fixture(scope="module")
def recordings(tmp_path_factory, synth):
    """One WAV per line, the three unseen voices taking turns, with a room noise floor."""
    directory = tmp_path_factory.mktemp("spoken")
    rng = np.random.default_rng(7)
    paths = []
    for k, line in enumerate(SPOKEN_SCRIPT):
        speaker = Speaker(Voice(TEST_VOICES[k % len(TEST_VOICES)], speed=160), 25.0, -3.0)
        samples = render(line, speaker, synth, rng)
        paths.append(write_wav(directory / f"{k:02d}.wav", samples, 16000))
    return paths


@pytest.mark.slow
def test_spoken_gluing_session(recordings, tmp_path, capsys):
    """The gluing task through speech: every recording is heard by the speech input, the
    dialogue runs on the bus (waiting for the robot after each line, as an operator would), and
    the robot's sentences are spoken into WAV files."""
    source = SpeechInput(SpeechPipeline(search="grammar"), microphone=False)
    heard = [source.hear(str(p)) for p in recordings]
    right = sum(h == s for h, s in zip(heard, SPOKEN_SCRIPT, strict=True))
    assert right >= len(SPOKEN_SCRIPT) - 2, heard
    sink = SpeechOutput(out_dir=tmp_path / "robot")

    async def main():
        config = SessionConfig(models_dir=tmp_path / "models", time_scale=0.0)
        async with Session(config) as session:
            session.listeners.append(sink.say)
            return await session.run_script([h for h in heard if h])

    transcript = asyncio.run(main())
    assert_in_order(" ".join(t for who, t in transcript if who == "robot"), GLUING_STEPS)
    spoken = sorted((tmp_path / "robot").glob("robot-*.wav"))
    # every sentence after the greeting (said before the sink was attached) was spoken
    assert len(spoken) == sum(who == "robot" for who, _ in transcript) - 1 > 10


@pytest.mark.slow
def test_chat_speech_command(recordings, tmp_path, monkeypatch, capsys):
    """``apprentice chat --speech`` runs the whole gluing task from WAV paths on stdin, waiting
    for the robot after each recording, and writes the robot's voice."""
    monkeypatch.setattr("sys.stdin", io.StringIO("".join(f"{p}\n" for p in recordings)))
    monkeypatch.setenv(OUT_ENV, str(tmp_path / "robot"))
    parser = argparse.ArgumentParser()
    chat_command.add_arguments(parser)
    args = parser.parse_args(["--speech", "--memory", "--models", str(tmp_path / "models"),
                              "--time-scale", "0", "--recogniser", "pocketsphinx"])  # fmt: skip
    assert chat_command.run(args) == 0
    out = capsys.readouterr().out
    assert "operator (heard): hello" in out
    assert_in_order(out, GLUING_STEPS)
    assert len(list((tmp_path / "robot").glob("robot-*.wav"))) == out.count("robot: ")


def test_input_skips_unreadable_and_silent_recordings(tmp_path, capsys):
    silent = write_wav(tmp_path / "silent.wav", np.zeros(16000, np.float32), 16000)
    source = SpeechInput(paths=io.StringIO(f"{silent}\n{tmp_path / 'missing.wav'}\n# comment\n"),
                         microphone=False)  # fmt: skip

    async def collect():
        return [line async for line in source.lines()]

    assert asyncio.run(collect()) == []
    out = capsys.readouterr().out
    assert "I did not hear anything" in out and "cannot listen" in out


def test_output_survives_a_missing_synthesiser(tmp_path, monkeypatch, capsys):
    from apprentice.speech.tts import ESPEAK_ENV, Synthesiser

    monkeypatch.setenv(ESPEAK_ENV, str(tmp_path / "no-espeak"))
    sink = SpeechOutput(Synthesiser(), out_dir=tmp_path)
    sink.say("Hello.")  # logs the error, does not raise
    assert "robot: Hello." in capsys.readouterr().out


def test_chat_takes_the_spoken_input_options_with_speech_only(tmp_path, capsys):
    from apprentice.speech.chat_io import speech_io

    parser = argparse.ArgumentParser()
    chat_command.add_arguments(parser)
    transform = str(tmp_path / "anna.mllr")
    assert chat_command.run(parser.parse_args(["--speaker", transform, "--memory"])) == 2
    assert "--speaker is an option of spoken input: add --speech" in capsys.readouterr().err
    assert chat_command.run(parser.parse_args(["--microphone", "--memory"])) == 2
    assert "--microphone is an option of spoken input: add --speech" in capsys.readouterr().err
    assert chat_command.run(parser.parse_args(["--speech", "--device", "2", "--memory"])) == 2
    assert "--device is an option of the microphone: add --microphone" in capsys.readouterr().err
    assert chat_command.run(parser.parse_args(["--speech", "--barge-in", "--memory"])) == 2
    assert "--barge-in is an option of the microphone" in capsys.readouterr().err
    assert chat_command.run(parser.parse_args(["--speech", "--echo-cancel", "--memory"])) == 2
    assert "--echo-cancel is an option of the microphone" in capsys.readouterr().err
    assert chat_command.run(parser.parse_args(["--recogniser", "whisper", "--memory"])) == 2
    assert "--recogniser is an option of spoken input" in capsys.readouterr().err
    source, _ = speech_io(parser.parse_args(["--speech"]))
    assert source.pipeline.search == "whisper"
    source, _ = speech_io(parser.parse_args(["--speech", "--recogniser", "pocketsphinx"]))
    assert source.pipeline.search == "grammar"
    source, _ = speech_io(parser.parse_args(["--speech", "--speaker", transform]))
    assert source.pipeline.speaker == transform
    assert source.pipeline._corrector_name() == "grammar+mllr"


@pytest.mark.slow
def test_spoken_chat_against_a_running_system(recordings, tmp_path):
    """``apprentice chat --connect E --speech``: the recordings are recognised in the chat's
    process, the dialogue, skills and robot run in two others, and the robot's sentences are
    spoken (into WAV files) where the operator is."""
    from tests.app.processes import Process
    from tests.knowledge.netutil import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = {"APPRENTICE_HOME": str(tmp_path / "home"), OUT_ENV: str(tmp_path / "robot")}
    robot = Process(["serve", "--units", "robot,watchdog", "--listen", endpoint,
                     "--time-scale", "0.1"], env=env)  # fmt: skip
    session = Process(["serve", "--units", "knowledge,skills,dialogue", "--connect", endpoint,
                       "--memory", "--models", str(tmp_path / "models")], env=env)  # fmt: skip
    try:
        robot.wait_for("ready")
        session.wait_for("ready")
        chat = Process(
            ["chat", "--connect", endpoint, "--speech", "--recogniser", "pocketsphinx"],
            env=env,
            stdin="".join(f"{p}\n" for p in recordings),
        )
        assert chat.stop_after(300) == 0, chat.output
        out = chat.output
        assert "operator (heard): hello" in out
        assert_in_order(out, GLUING_STEPS)
        assert len(list((tmp_path / "robot").glob("robot-*.wav"))) == out.count("robot: ") > 10
        assert any("produced" in line for line in robot.lines)  # the robot's process glued
    finally:
        session.stop()
        robot.stop()
