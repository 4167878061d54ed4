"""espeak-ng synthesis: real audio, configurable voices, clear errors when espeak-ng is missing."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from apprentice.speech import tts
from apprentice.speech.device import AudioDeviceError
from apprentice.speech.tts import Synthesiser, SynthesisError, Voice


def test_synthesise_gives_speech(synth):
    samples, rate = synth.synthesise("glue the head")
    assert rate == 22050
    assert samples.dtype == np.float32 and samples.ndim == 1
    assert 0.4 < samples.size / rate < 3.0
    assert np.sqrt(np.mean(samples**2)) > 0.01


def test_speed_changes_duration(synth):
    slow, _ = synth.synthesise("start teaching mode", Voice("en-us", speed=100))
    fast, _ = synth.synthesise("start teaching mode", Voice("en-us", speed=300))
    assert slow.size > 1.8 * fast.size


def test_voices_differ(synth):
    a, _ = synth.synthesise("stop", Voice("en-us+m1"))
    b, _ = synth.synthesise("stop", Voice("en-gb+f3", pitch=80))
    assert a.size != b.size or not np.allclose(a, b)


def test_to_wav_writes_pcm16(synth, tmp_path):
    path = synth.to_wav("use point glue", tmp_path / "sub" / "out.wav")
    info = sf.info(path)
    assert info.samplerate == 22050 and info.channels == 1 and info.subtype == "PCM_16"
    assert not list(path.parent.glob("*.tmp*"))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"speed": 10}, "speed"), ({"pitch": 120}, "pitch"), ({"amplitude": -1}, "amplitude"),
     ({"name": "en us"}, "name")],
)  # fmt: skip
def test_voice_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Voice(**kwargs)


def test_voice_language():
    assert Voice("en-gb-scotland+m3").language == "en-gb-scotland"


def test_missing_espeak_names_the_package(tmp_path):
    synth = Synthesiser(binary=tmp_path / "no-such-espeak-ng")
    with pytest.raises(SynthesisError, match="apt-get install espeak-ng"):
        synth.synthesise("hello")


def test_missing_espeak_from_environment(monkeypatch):
    monkeypatch.setenv(tts.ESPEAK_ENV, "/nonexistent/espeak-ng")
    with pytest.raises(SynthesisError, match="espeak-ng not found"):
        Synthesiser().synthesise("hello")


def test_unknown_voice_is_a_clear_error():
    with pytest.raises(SynthesisError, match="no-such-voice"):
        Synthesiser(Voice("no-such-voice")).synthesise("hello")


def test_empty_text_is_refused(synth):
    with pytest.raises(ValueError, match="text"):
        synth.synthesise("   ")


def test_play_without_device_says_what_is_missing(synth):
    try:
        import sounddevice as sd

        sd.query_devices(kind="output")
    except Exception:  # no PortAudio or no device: the case on the CI machines
        with pytest.raises(AudioDeviceError, match="sound device"):
            synth.play("hello")
    else:
        pytest.skip("a sound device exists here")


def test_training_and_test_voices_share_no_variant():
    from apprentice.speech.voices import TEST_VOICES, TRAIN_VOICES

    def variant(name):
        return name.split("+", 1)[1].lower()

    assert not {variant(v) for v in TRAIN_VOICES} & {variant(v) for v in TEST_VOICES}
    assert len(set(TRAIN_VOICES)) == len(TRAIN_VOICES)


def test_a_speaker_label_names_its_voice():
    from apprentice.speech.voices import Speaker, voice_of

    speaker = Speaker(Voice("en-gb-x-rp+m5", speed=150, pitch=60), snr_db=22.4, gain_db=-3.0)
    assert speaker.label == "en-gb-x-rp+m5/s150/p60/snr22"
    assert voice_of(speaker.label) == "en-gb-x-rp+m5"
