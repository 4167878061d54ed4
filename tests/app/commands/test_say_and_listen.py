"""``apprentice say`` and ``apprentice listen`` end to end (real synthesiser and recogniser)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import soundfile as sf

from apprentice.app.commands import listen, say
from apprentice.speech.tts import ESPEAK_ENV


def _args(module, argv):
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return parser.parse_args(argv)


def test_say_writes_a_wav(tmp_path):
    out = tmp_path / "hello.wav"
    assert say.run(_args(say, ["hello", "operator", "--out", str(out), "--voice", "en-gb+f2"])) == 0
    assert sf.info(out).duration > 0.5


def test_say_without_espeak_names_the_package(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(ESPEAK_ENV, str(tmp_path / "missing-espeak-ng"))
    assert say.run(_args(say, ["hello", "--out", str(tmp_path / "x.wav")])) == 2
    assert "apt-get install espeak-ng" in capsys.readouterr().err


def test_say_rejects_bad_voice_settings(tmp_path, capsys):
    assert say.run(_args(say, ["hello", "--speed", "5", "--out", str(tmp_path / "x.wav")])) == 2
    assert "speed" in capsys.readouterr().err


def test_listen_prints_nbest_correction_and_frame(tmp_path, synth, capsys):
    wav = tmp_path / "cmd.wav"
    synth.to_wav("use point glue", wav)
    silent = tmp_path / "silent.wav"
    sf.write(silent, np.zeros(16000, np.float32), 16000)
    files = [str(wav), str(silent), str(tmp_path / "missing.wav")]
    status = listen.run(_args(listen, [*files, "--search", "grammar"]))
    captured = capsys.readouterr()
    assert status == 2 and "missing.wav" in captured.err
    first, second = (json.loads(line) for line in captured.out.splitlines())
    assert first["nbest"] and {"text", "score"} <= set(first["nbest"][0])
    assert first["text"] == "use point glue"
    assert first["frame"] == {"intent": "set_parameters", "slots": {"glue_type": "point"}}
    assert second["message"] == "I did not hear anything" and second["frame"] is None
    assert first["second_opinion"] is None  # pocketsphinx's search asks no second model


def test_listen_asks_whisper_base_for_a_second_opinion_unless_told_not_to():
    from apprentice.speech.whisper import SECOND_OPINION, second_opinion_of

    assert second_opinion_of(_args(listen, ["x.wav"])) == SECOND_OPINION == "base"
    assert second_opinion_of(_args(listen, ["x.wav", "--no-second-opinion"])) is None


def test_listen_strict_refuses_other_rates(tmp_path, synth, capsys):
    wav = tmp_path / "cmd22k.wav"
    synth.to_wav("stop", wav)  # espeak-ng writes 22050 Hz
    assert listen.run(_args(listen, [str(wav), "--strict"])) == 2
    assert "22050 Hz" in capsys.readouterr().err


def test_listen_takes_files_or_the_microphone(tmp_path, capsys):
    assert listen.run(_args(listen, [])) == 2
    assert "give WAV files or --microphone" in capsys.readouterr().err
    wav = str(tmp_path / "x.wav")
    assert listen.run(_args(listen, ["--microphone", wav])) == 2
    assert "one of the two" in capsys.readouterr().err
    assert listen.run(_args(listen, ["--count", "2", wav])) == 2
    assert "--device, --count and --no-spotter go with --microphone" in capsys.readouterr().err
    assert listen.run(_args(listen, ["--no-spotter", wav])) == 2
    assert "go with --microphone" in capsys.readouterr().err
    assert listen.run(_args(listen, ["--microphone", "--count", "-1"])) == 2
    assert "--count must be >= 0" in capsys.readouterr().err


def test_say_without_a_sound_device_says_what_is_missing(monkeypatch, capsys):
    """PortAudio's "Error querying device -1" names no cause: say names the device and --out."""
    from apprentice.speech import device

    class NoDevices:
        @staticmethod
        def query_devices(kind=None):
            raise RuntimeError("Error querying device -1")

    monkeypatch.setattr(device, "sounddevice", lambda: NoDevices)
    assert say.run(_args(say, ["hello"])) == 2
    err = capsys.readouterr().err
    assert "no loudspeaker (output) sound device" in err and "--out FILE.wav" in err
    assert "Traceback" not in err


def test_the_robots_voice_goes_under_the_apprentice_home(tmp_path, monkeypatch):
    from apprentice.speech.chat_io import OUT_ENV, SpeechOutput

    monkeypatch.delenv(OUT_ENV, raising=False)
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    assert SpeechOutput().out_dir == tmp_path / "home" / "speech-out"


def test_listen_with_whisper_base_assembles_it_under_the_home_and_hears(tmp_path, synth, capsys,
                                                                       monkeypatch):  # fmt: skip
    from apprentice.speech import whisper

    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    wav = tmp_path / "stop.wav"
    synth.to_wav("stop the robot", wav)
    assert listen.run(_args(listen, [str(wav), "--whisper-model", "base"])) == 0
    assert json.loads(capsys.readouterr().out)["text"] == "stop the robot"
    assert (tmp_path / "home" / "models" / "whisper-base" / "model.bin").is_file()
    assert listen.run(_args(listen, [str(wav), "--whisper-model", "base", "--search", "lm"])) == 2
    assert "--whisper-model is Whisper's" in capsys.readouterr().err
    missing = whisper.PackagedModel(("no-such-part==1.0",), "no_such_part/data", ("x/y",), "0")
    monkeypatch.setitem(whisper.MODELS, "base", missing)
    assert listen.run(_args(listen, [str(wav), str(wav), "--whisper-model", "base"])) == 1
    err = capsys.readouterr().err.strip()
    assert (
        err
        == "apprentice listen: the Whisper model is not installed: pip install no-such-part==1.0"
    )
