"""The spoken chat in a room, in real time: the microphone hears the operator *and* the robot.

The sound card is :class:`~apprentice.speech.room.VirtualRoom` (a PulseAudio null sink, paced
by the server's clock): the robot's voice is played into the room, the microphone records the
room, and the operator's lines are played into it when the robot has finished speaking. So the
microphone hears the robot's own voice as a microphone beside a loudspeaker would, and the half
duplex must keep the robot from taking its own words for the operator's, while the operator's
are all taken.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from apprentice.speech.room import VirtualRoom
from apprentice.speech.tts import Voice, write_wav
from apprentice.speech.voices import TEST_VOICES, Speaker, render

#: The command-line entry point of the virtual environment the tests run in.
APPRENTICE = str(Path(sys.executable).with_name("apprentice"))

@pytest.fixture
def room(tmp_path):
    """The virtual room (a PulseAudio server of the test's own)."""
    with VirtualRoom(tmp_path / "room") as room:
        yield room


#: The operator's side of a session up to the robot's learning.
SESSION = ["hello", "take the bear", "glue the head", "use point glue",
           "points five millimetres apart", "start teaching mode", "stop teaching", "yes"]


@pytest.mark.slow
def test_chat_in_a_room_hears_the_operator_not_itself(room, tmp_path, synth):
    rng = np.random.default_rng(11)
    lines = []
    for k, text in enumerate(SESSION):
        speaker = Speaker(Voice(TEST_VOICES[k % len(TEST_VOICES)], speed=160), 30.0, -3.0)
        lines.append(write_wav(tmp_path / f"{k:02d}.wav", render(text, speaker, synth, rng), 16000))
    log_path = tmp_path / "chat.log"
    proc = subprocess.Popen([APPRENTICE, "-v", "chat", "--speech", "--microphone", "--memory",
                             "--time-scale", "0", "--models", str(tmp_path / "models")],
                            env=room.env, stdout=subprocess.PIPE, stderr=log_path.open("w"),
                            text=True)  # fmt: skip
    out: list[str] = []
    reader = threading.Thread(target=lambda: out.extend(proc.stdout), daemon=True)
    reader.start()
    timer = threading.Timer(300, proc.kill)  # a hung session fails the test, not the suite
    timer.start()
    try:
        for wav in lines:
            robot_said = sum(line.startswith("robot: ") for line in out)
            while sum(line.startswith("robot: ") for line in out) == robot_said or not any(
                line.startswith("(listening)") for line in out
            ):  # the robot answers (or greets) first
                assert proc.poll() is None, "".join(out) + log_path.read_text()
                time.sleep(0.1)
            room.wait_until_quiet()  # and finishes speaking, as an operator would wait
            room.play(wav)
        deadline = time.monotonic() + 120
        while not any(line.startswith("robot: I have learned") for line in out):
            assert time.monotonic() < deadline, "".join(out) + log_path.read_text()
            time.sleep(0.2)
        room.wait_until_quiet()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    finally:
        timer.cancel()
    reader.join(timeout=5)
    text, log = "".join(out), log_path.read_text()
    assert proc.returncode == 130, text + log
    heard = [line.split(": ", 1)[1].strip() for line in out
             if line.startswith("operator (heard): ")]  # fmt: skip
    assert heard == SESSION, text
    # the microphone did hear the robot's voice, and let none of it through
    assert "not taken, heard while the robot spoke" in log, log
