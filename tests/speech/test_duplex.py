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
from apprentice.speech.room import VirtualRoom
from apprentice.speech.tts import Synthesiser, Voice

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


def test_it_plays_the_robot_and_records_the_room(room):
    """Sentences are played to the end, and the room comes back frame by frame. (How much of
    the echo is cancelled depends on the machine's load: 15-30 dB idle, 7 dB in a CI run with
    the other tests beside it, measured with scratch scripts (docs/speech.md); what it buys is
    measured by benchmarks/bench_barge_in.py.)"""
    robot = Synthesiser(Voice("en-us", speed=160))
    samples, rate = robot.synthesise(ROBOT)
    duplex = DuplexAudio()
    duplex.start()
    try:
        frames, until = [], time.monotonic() + samples.size / rate + 0.8
        player = threading.Thread(target=duplex.play, args=(samples, rate))
        player.start()
        while time.monotonic() < until:
            frame = duplex.read(timeout=1.0)
            assert frame is not None and frame.shape == (FRAME,)
            frames.append(frame)
        player.join(timeout=10)
        assert not player.is_alive()  # the sentence was played to its end
    finally:
        duplex.close()
    assert len(frames) * FRAME / 16000 > 0.8 * samples.size / rate  # the room came back
    assert _level(frames) > -70  # and was not silence
