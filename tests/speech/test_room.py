"""The spoken chat in a room, in real time: the microphone hears the operator *and* the robot.

The sound card is :class:`~apprentice.speech.room.VirtualRoom` (a PulseAudio null sink, paced
by the server's clock): the robot's voice is played into the room, the microphone records the
room, and the operator's lines are played into it when the robot has finished speaking. So the
microphone hears the robot's own voice as a microphone beside a loudspeaker would, and the half
duplex must keep the robot from taking its own words for the operator's, while the operator's
are all taken.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from apprentice.speech.room import VirtualRoom
from apprentice.speech.tts import Voice, write_wav
from apprentice.speech.voices import TEST_VOICES, Speaker, render
from tests.waiting import wait_until

from .chat_process import TEACHING_SESSION, ChatProcess


@pytest.fixture
def room(tmp_path):
    """The virtual room (a PulseAudio server of the test's own)."""
    with VirtualRoom(tmp_path / "room") as room:
        yield room


@pytest.mark.slow
def test_chat_in_a_room_hears_the_operator_not_itself(room, tmp_path, synth):
    rng = np.random.default_rng(11)
    lines = []
    for k, text in enumerate(TEACHING_SESSION):
        speaker = Speaker(Voice(TEST_VOICES[k % len(TEST_VOICES)], speed=160), 30.0, -3.0)
        lines.append(write_wav(tmp_path / f"{k:02d}.wav", render(text, speaker, synth, rng), 16000))
    chat = ChatProcess(
        [
            "--speech",
            "--recogniser",
            "pocketsphinx",  # the teaching session's lines are the operator sentences
            "--microphone",
            "--memory",
            "--time-scale",
            "0",
            "--models",
            str(tmp_path / "models"),
        ],
        room.env,
        tmp_path / "chat.log",
    )
    chat.wait_for("(listening)")  # after the robot's greeting
    for wav in lines:
        # the robot has finished speaking, as an operator would wait: every sentence it printed
        # has been played (its voice begins after its sentence is printed: synthesis, and the
        # output stream's start), and the room has been quiet since; its answer so far is
        # counted then (counted before, an answer of two sentences could be counted as one, and
        # its second taken for the answer to the next line)
        chat.wait_until_played(chat.said("robot: "))
        room.wait_until_quiet(for_s=2.0)
        answers = chat.said("robot: ")
        room.play(wav)
        chat.wait_for("robot: ", count=answers + 1)  # and it answers
    chat.wait_for("robot: I have learned")
    room.wait_until_quiet()
    assert chat.interrupt() == 130, chat.transcript
    assert chat.heard() == TEACHING_SESSION, chat.transcript
    # the microphone did hear the robot's voice, and let none of it through
    assert "not taken, heard while the robot spoke" in chat.transcript, chat.transcript


def test_the_loudspeaker_plays_every_sentence_and_tells_the_floor(room):
    """Two sentences, the second after the player was closed once: the microphone hears both
    in the room, and the floor was told both lengths. (Measured in the room: ALSA's file plugin
    writes its buffer out again on close, so its file's length says little.)"""
    code = (
        "import time\n"
        "from apprentice.speech.chat_io import SpeechOutput\n"
        "from apprentice.speech.microphone import HalfDuplex, Microphone\n"
        "floor, heard = HalfDuplex(tail=0.0), []\n"
        "recording = Microphone().listen(heard.append)  # no floor: hear the robot\n"
        "time.sleep(0.5)\n"
        "out = SpeechOutput(floor=floor)\n"
        "out.say('The glue is ready.')\n"
        "out.close()\n"  # the player starts again for the next sentence
        "out.say('Shall I start?')\n"
        "out.close()\n"
        "time.sleep(1.0)\n"
        "recording.stop()\n"
        "print(floor.left, sum(u.samples.size / u.rate for u in heard))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], env=room.env, capture_output=True,
                          text=True, timeout=120, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    turn, heard_s = map(float, proc.stdout.split()[-2:])
    assert 2.0 < turn < 3.0  # the two sentences' lengths (1.2 s each)
    assert heard_s > 0.75 * turn  # both were played (one alone is under half)


def _loud_span(raw: bytes, rate: int = 16000) -> float:
    """Seconds from the first to the last loud 50 ms block (above -40 dBFS) of s16le audio."""
    x = np.frombuffer(raw[: len(raw) // 1600 * 1600], "<i2").astype(np.float64) / 32768
    level = 10 * np.log10(np.mean(x.reshape(-1, rate // 20) ** 2, axis=1) + 1e-12)
    loud = np.flatnonzero(level > -40)
    return (loud[-1] - loud[0] + 1) / 20 if loud.size else 0.0


def test_the_voice_plays_on_while_another_thread_holds_the_interpreter(room, tmp_path):
    """A recognition holds Python's interpreter lock for tenths of a second (seconds on a busy
    machine) while the robot speaks: the voice must not wait for it, or it goes on past the
    robot's turn and the microphone takes its tail for the operator (a 2 s tone played through
    sounddevice's callback beside this spinning thread filled 33 s of the room). PortAudio is
    started before the thread spins, as the chat starts it (``available``) before it
    recognises: its start makes hundreds of calls that each wait up to 0.2 s for the lock, and
    took 50 s of this test's 54 when the thread already spun."""
    code = (
        "import sys, threading\n"
        "import numpy as np\n"
        "from apprentice.speech.device import available, play\n"
        "assert available('output')\n"
        "tone = 0.3 * np.sin(2 * np.pi * 440 * np.arange(32000) / 16000)\n"
        "def spin():\n"
        "    while True:\n"
        "        pass\n"
        "sys.setswitchinterval(0.2)  # the spinning thread keeps the lock for 0.2 s at a time\n"
        "threading.Thread(target=spin, daemon=True).start()\n"
        "play(tone, 16000)\n"
    )
    recorded = tmp_path / "room.raw"
    with recorded.open("wb") as out:
        ear = subprocess.Popen(["parec", "--raw", "--format=s16le", "--channels=1", "--rate=16000",
                                "--latency-msec=50", "-d", "room.monitor"], env=room.env,
                               stdout=out)  # fmt: skip
        try:
            wait_until(lambda: recorded.stat().st_size > 0, timeout=30)  # the ear listens
            proc = subprocess.run([sys.executable, "-c", code], env=room.env,
                                  capture_output=True, text=True, timeout=120)  # fmt: skip
            room.wait_until_quiet(for_s=1.0)
        finally:
            ear.terminate()
            ear.wait(timeout=10)
    assert proc.returncode == 0, proc.stderr
    assert 1.8 <= _loud_span(recorded.read_bytes()) <= 2.5
