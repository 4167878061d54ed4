"""The sound device's own process: one duplex stream that plays the robot's voice, records the
room and cancels the echo. In the virtual room (a PulseAudio null sink), in real time; the
device process is spawned with the room's environment, so it loads PortAudio for the room."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.speech.device import AudioDeviceError
from apprentice.speech.duplex import FRAME, DuplexAudio, _Playlist
from apprentice.speech.microphone import HalfDuplex, Microphone
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.room import VirtualRoom
from apprentice.speech.tts import Synthesiser, Voice, write_wav
from apprentice.speech.voices import TEST_VOICES, Speaker, render

ROBOT = "Hello, I am ready to help. Shall we glue the bear or the rabbit today?"


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, 2000), min_size=1, max_size=5), st.integers(1, 700))
def test_the_playlist_plays_each_sentence_once_in_order_then_silence(lengths, n):
    playlist, sentences = _Playlist(), []
    for key, length in enumerate(lengths):
        pcm = np.arange(1, length + 1, dtype=np.int16) * (1 if key % 2 else -1)
        playlist.add(key, pcm)
        sentences.append(pcm)
    total = sum(lengths)
    played, ended = [], []
    for _ in range(total // n + 2):
        frame, done = playlist.frame(n)
        assert frame.shape == (n,) and frame.dtype == np.int16
        played.append(frame)
        ended += done
    played = np.concatenate(played)
    assert np.array_equal(played[:total], np.concatenate(sentences))
    assert not played[total:].any()
    assert ended == list(range(len(lengths)))


def test_a_closed_device_does_not_play():
    duplex = DuplexAudio()
    duplex.close()
    with pytest.raises(AudioDeviceError, match="closed"):
        duplex.play(np.zeros(100, np.float32), 16000)


@pytest.fixture
def room(tmp_path, monkeypatch):
    """The virtual room, and this process's environment pointing at it (the device's process
    is spawned with it)."""
    with VirtualRoom(tmp_path / "room") as room:
        for name in ("HOME", "XDG_RUNTIME_DIR", "APPRENTICE_HOME"):
            monkeypatch.setenv(name, room.env[name])
        yield room


def test_a_missing_device_is_named(room):
    with pytest.raises(AudioDeviceError, match=r"the sound device failed.*no-such-card"):
        DuplexAudio("no-such-card").start()


def _level(frames) -> float:
    x = np.concatenate(frames).astype(np.float64) / 32768
    return 10 * np.log10(np.mean(x * x) + 1e-12)


def test_it_plays_and_cancels_its_own_echo(room):
    robot = Synthesiser(Voice("en-us", speed=160))
    samples, rate = robot.synthesise(ROBOT)
    duplex = DuplexAudio()
    duplex.start()
    try:
        levels = []
        for _ in range(3):
            frames, until = [], time.monotonic() + samples.size / rate + 0.8
            player = threading.Thread(target=duplex.play, args=(samples, rate))
            player.start()
            while time.monotonic() < until:
                frame = duplex.read(timeout=1.0)
                assert frame is not None and frame.shape == (FRAME,)
                frames.append(frame)
            player.join()
            levels.append(_level(frames))
    finally:
        duplex.close()
    played = 20 * np.log10(np.sqrt(np.mean(samples**2)))
    # the room heard the sentence at its level; after two sentences the echo is cancelled
    assert played - levels[-1] > 15, (played, levels)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x[np.abs(x) > 1e-3]))))


@pytest.mark.slow
def test_a_stop_said_over_the_robot_is_heard(room, tmp_path, synth):
    """The chat's set-up: after five sentences of the robot alone, the operator says "stop" into
    the room 0.5, 2 or 3.5 s into its third, fourth and fifth, as loud as the robot. Without the
    canceller none of 18 such stops was taken (``bench_barge_in.py``), with it 11; here at least
    one of the three must be."""
    from apprentice.speech.chat_io import SpeechOutput, is_stop_order, taken

    robot = Synthesiser(Voice("en-us", speed=160))
    operator = render("stop", Speaker(Voice(TEST_VOICES[0], speed=160), 30.0, 0.0), synth,
                      np.random.default_rng(2))  # fmt: skip
    operator *= _rms(robot.synthesise(ROBOT)[0]) / _rms(operator)
    stop = write_wav(tmp_path / "stop.wav", np.clip(operator, -1, 1), 16000)
    duplex, floor, heard = DuplexAudio(), HalfDuplex(0.8), []
    sink = SpeechOutput(robot, floor=floor, duplex=duplex)
    recording = Microphone(duplex=duplex).listen(heard.append, floor)
    pipeline, stops, seen = SpeechPipeline(), 0, []
    try:
        for _ in range(5):  # the canceller converges over the robot's first sentences
            sink.say(ROBOT)
        sink.close()
        for offset in (0.5, 2.0, 3.5):
            time.sleep(1.0)
            heard.clear()
            sink.say(ROBOT)
            time.sleep(offset)
            room.play(stop)
            sink.close()
            time.sleep(2.0)
            results = [(pipeline.understand(u.samples, u.rate), u.over_robot) for u in heard]
            seen.append([r.text for r, _ in results])
            stops += any(taken(r, over) and is_stop_order(r) for r, over in results)
    finally:
        recording.stop()
    assert stops >= 1, seen
