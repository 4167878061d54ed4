"""The camera's frames and the checks of the page's recordings."""

from __future__ import annotations

import io

import numpy as np
import pytest
import soundfile as sf

from apprentice.station.voice import SpeechInputError, read_recording


def test_the_camera_streams_640x480_jpeg_frames_of_the_arm():
    from PIL import Image

    from apprentice.robot.kinematics import REST_POSTURE
    from apprentice.station.camera import CameraStreamer

    camera = CameraStreamer(lambda: REST_POSTURE, fps=10)
    camera.start()
    try:
        frame = camera.snapshot(timeout=60)
        assert camera.failed is None
    finally:
        camera.stop()
    image = Image.open(io.BytesIO(frame))
    assert image.format == "JPEG" and image.size == (640, 480)
    pixels = np.asarray(image)
    assert pixels.std() > 10  # a picture, not a blank


def _wav(seconds: float, rate: int = 16000, channels: int = 1) -> bytes:
    buffer = io.BytesIO()
    sf.write(buffer, np.zeros((int(seconds * rate), channels)), rate, format="WAV")
    return buffer.getvalue()


def test_a_recording_is_read_as_mono():
    samples, rate = read_recording(_wav(1.0, 48000, channels=2))
    assert rate == 48000 and samples.shape == (48000,)


@pytest.mark.parametrize(
    ("data", "message"),
    [(b"", "empty"), (b"RIFF nonsense", "not a sound file"), (_wav(0.0), "no sample"),
     (_wav(31.0, 8000), "at most 30 s")],
)  # fmt: skip
def test_bad_recordings_are_refused_in_one_sentence(data, message):
    with pytest.raises(SpeechInputError, match=message):
        read_recording(data)


def test_the_recognisers_beam_is_live_and_applies_to_the_next_recording():
    from apprentice.bus import Bus
    from apprentice.speech.tts import Synthesiser
    from apprentice.station.voice import BrowserSpeech

    speech = BrowserSpeech(Bus())
    assert speech.beam == 5  # Whisper's default
    samples, rate = Synthesiser().synthesise(
        "glue the outline of the rabbit at twelve millimetres per second"
    )
    wide = speech._understand(samples, rate)
    speech.beam = 1
    narrow = speech._understand(samples, rate)
    assert speech.pipeline.recogniser.beam_size == 1
    assert len(narrow.recognition.nbest) == 1 < len(wide.recognition.nbest)


def test_a_beam_that_is_not_live_is_refused():
    from apprentice.bus import Bus
    from apprentice.speech.pipeline import SpeechPipeline
    from apprentice.station.voice import BrowserSpeech

    speech = BrowserSpeech(Bus(), pipeline=SpeechPipeline(search="grammar"))
    with pytest.raises(ValueError, match="grammar recogniser's beam is not live"):
        speech.beam = 3
    assert speech.beam == 5
