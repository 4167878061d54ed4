"""The microphone and loudspeaker path, through the real sounddevice, PortAudio and ALSA.

These machines have no sound card, so each test runs ``apprentice`` in a process of its own
whose ALSA configuration (``$HOME/.asoundrc``) makes the default device ALSA's ``file`` plugin:
what is recorded is read from a raw file of synthesised speech, what is played is written to
another. Everything above ALSA (PortAudio, sounddevice, the endpointer, the recogniser, the
dialogue) is the code a robot cell runs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from apprentice.speech.tts import Voice
from apprentice.speech.voices import TEST_VOICES, Speaker, render, speak

from .chat_process import APPRENTICE, TEACHING_SESSION, ChatProcess, assert_in_order

RATE = 16000


def _room(seconds: float, rng: np.random.Generator) -> np.ndarray:
    """A quiet room: noise at about -60 dBFS."""
    return (rng.standard_normal(int(seconds * RATE)) * 1e-3).astype(np.float32)


def _speech(lines, synth, lead: float = 1.0, seed: int = 3) -> tuple[np.ndarray, list[float]]:
    """``lines`` spoken in turn by the unseen test voices after ``lead`` seconds of room, a
    second of room between them, and a long quiet tail (ALSA's file plugin repeats stale audio
    after the end of its file); and the time (s) each line starts."""
    rng = np.random.default_rng(seed)
    parts, starts = [_room(lead, rng)], []
    for k, line in enumerate(lines):
        speaker = Speaker(Voice(TEST_VOICES[k % len(TEST_VOICES)], speed=160), 30.0, -3.0)
        starts.append(sum(x.size for x in parts) / RATE)
        parts += [render(line, speaker, synth, rng), _room(1.0, rng)]
    parts.append(_room(60.0, rng))
    return np.concatenate(parts), starts


def _sound_card(home: Path, recorded: np.ndarray | None) -> tuple[dict, Path]:
    """An environment whose default ALSA device records ``recorded`` and plays into a file."""
    home.mkdir(parents=True, exist_ok=True)
    mic, played = home / "microphone.raw", home / "loudspeaker.raw"
    if recorded is not None:
        mic.write_bytes((np.clip(recorded, -1, 1) * 32767).astype("<i2").tobytes())
    (home / ".asoundrc").write_text(
        "pcm.!default {\n  type file\n  slave.pcm \"null\"\n"
        f'  file "{played}"\n' + (f'  infile "{mic}"\n' if recorded is not None else "")
        + '  format "raw"\n}\n'
    )  # fmt: skip
    # PortAudio loads every ALSA plugin, PulseAudio's too, whose client makes its runtime
    # directory in $XDG_RUNTIME_DIR or else a new /tmp/pulse-* (linked from this $HOME) that
    # nobody removes: it goes into the test's directory
    run = home / "run"
    run.mkdir(mode=0o700, exist_ok=True)
    env = {**os.environ, "HOME": str(home), "XDG_RUNTIME_DIR": str(run),
           "APPRENTICE_HOME": str(home / "apprentice"),
           "APPRENTICE_LOG": str(home / "apprentice.log")}  # fmt: skip
    return env, played


def _apprentice(args, env, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([APPRENTICE, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)  # fmt: skip


def _python(code: str, env) -> list[str]:
    """The lines ``python -c code`` prints in ``env`` (it must succeed)."""
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=120, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.splitlines()


def test_listen_to_the_microphone(tmp_path, synth):
    env, _ = _sound_card(tmp_path / "home", _speech(["glue the head", "stop"], synth)[0])
    proc = _apprentice(["listen", "--microphone", "--vad", "silero", "--count", "2"], env)
    assert proc.returncode == 0, proc.stderr
    lines = [json.loads(line) for line in proc.stdout.splitlines()]
    assert {"spotted": "stop"} in lines  # the spotter's, before the recogniser's line
    results = [r for r in lines if "utterance" in r]
    assert [r["utterance"] for r in results] == [1, 2]
    assert results[0]["text"] in ("glue the head", "")  # right, or refused: never a guess
    assert results[1]["text"] == "stop" and results[1]["frame"]["intent"] == "stop"
    assert "listening on input device" in Path(env["APPRENTICE_LOG"]).read_text()  # the log


@pytest.mark.slow
def test_listen_prints_a_spotted_stop_while_a_recognition_is_under_way(tmp_path, synth):
    """``listen --microphone`` prints the spotter's stop at once, not behind the recognition of
    the command said before it: the test's pipeline hands the first recognition back only once
    the stop is printed (a loop that waited for the recognition would print it after, when the
    wait gave up, 20 s on)."""
    env, _ = _sound_card(tmp_path / "home", _speech(["glue the head", "stop"], synth)[0])
    code = (
        "import sys, threading\n"
        "from apprentice.app.commands.listen import _listen_to_microphone\n"
        "from apprentice.speech.microphone import Microphone\n"
        "from apprentice.speech.pipeline import SpeechPipeline\n"
        "class Watched:\n"
        "    spotted = threading.Event()\n"
        "    def __init__(self, out):\n"
        "        self.out = out\n"
        "    def write(self, text):\n"
        "        if 'spotted' in text:\n"
        "            self.spotted.set()\n"
        "        return self.out.write(text)\n"
        "    def flush(self):\n"
        "        self.out.flush()\n"
        "class AfterTheStop(SpeechPipeline):\n"
        "    def understand(self, samples, rate):\n"
        "        result = super().understand(samples, rate)\n"
        "        Watched.spotted.wait(20)\n"
        "        return result\n"
        "sys.stdout = Watched(sys.stdout)\n"
        "microphone = Microphone(vad='silero', spotter=True)\n"
        "sys.exit(_listen_to_microphone(AfterTheStop(search='grammar'), microphone, 2))\n"
    )
    lines = [json.loads(line) for line in _python(code, env)]
    assert lines[0] == {"spotted": "stop"}, lines
    assert [r.get("utterance") for r in lines[1:]] == [1, 2], lines


def test_what_is_heard_during_the_robots_turn_is_marked(tmp_path, synth):
    """Half duplex on the real device: the robot's turn covers the first command, not the
    second."""
    recorded, starts = _speech(["glue the head", "stop"], synth)
    env, _ = _sound_card(tmp_path / "home", recorded)
    code = (
        "from apprentice.speech.microphone import HalfDuplex, Microphone\n"
        "from apprentice.speech.pipeline import SpeechPipeline\n"
        "floor = HalfDuplex(tail=0.0)\n"
        f"floor.robot_speaks({starts[1] - 0.5})\n"
        "utterances = Microphone().utterances(floor)\n"
        "for _ in range(2):\n"
        "    heard = next(utterances)\n"
        "    print(SpeechPipeline(search='grammar').understand(heard.samples, heard.rate).text,\n"
        "          heard.over_robot)\n"
        "utterances.close()\n"
    )
    assert _python(code, env) == ["glue the head True", "stop False"]


def test_a_stop_spotted_during_the_robots_turn_carries_the_robots_words(tmp_path, synth):
    """The spotter on the real device: a stop heard during the robot's turn is marked, with the
    words the robot was saying (the chat drops it when they hold it: the robot's own voice);
    one heard after the turn is not."""
    recorded, starts = _speech(["stop", "stop"], synth)
    env, _ = _sound_card(tmp_path / "home", recorded)
    code = (  # the robot's "stop" said at about 0.4-0.8 s, the operator's at 1-1.5 s
        "from apprentice.speech.microphone import HalfDuplex, Microphone\n"
        "floor = HalfDuplex(tail=0.0)\n"
        f"floor.robot_speaks({starts[1] - 0.5}, \"Say 'stop' at any time.\")\n"
        "utterances = Microphone(vad='silero', spotter=True).utterances(floor)\n"
        "spotted = []\n"
        "while len(spotted) < 2:\n"
        "    heard = next(utterances)\n"
        "    if heard.spotted:\n"
        "        spotted.append(heard)\n"
        "        print(heard.spotted.split()[0], heard.over_robot,\n"
        "              ' '.join(sorted(heard.robot_words)))\n"
        "utterances.close()\n"
    )
    assert _python(code, env) == ["stop True any at say stop time", "stop False "]


def test_half_duplex_counts_the_robots_turn_in_recorded_audio():
    from apprentice.speech.microphone import HalfDuplex

    floor = HalfDuplex(tail=0.5)
    assert not floor.robot_turn(0.03)  # nobody speaks yet
    floor.robot_speaks(1.0)
    floor.robot_speaks(0.5)  # a second sentence follows the first, with one tail after both
    turn = [floor.robot_turn(0.25) for _ in range(10)]
    assert turn == [True] * 8 + [False] * 2
    with pytest.raises(ValueError, match="seconds must be >= 0"):
        floor.robot_speaks(-1.0)


def test_half_duplex_knows_the_words_the_robot_is_saying():
    from apprentice.speech.microphone import HalfDuplex

    floor = HalfDuplex(tail=0.5)
    assert floor.words() == frozenset()
    floor.robot_speaks(2.2, "I am gluing right now.")
    floor.robot_speaks(3.4, "Say 'stop' if you want me to stop.")  # after it, from 2.2 s on
    # "stop" is said at 2.7-3.1 s and 5.1-5.5 s of the turn (its characters' place)
    heard = {}
    for k in range(24):
        heard[k / 4] = floor.words(margin=0.2)
        assert floor.robot_turn(0.25)
    assert "stop" not in heard[1.0] and "gluing" in heard[1.0] and "'stop'" not in heard[3.0]
    assert "stop" in heard[2.75] and "stop" in heard[3.0] and "stop" in heard[5.25]
    assert "stop" not in heard[4.0] and "want" in heard[4.0]
    while floor.robot_turn(0.25):
        pass
    assert floor.words() == frozenset()  # the turn is over
    floor.robot_speaks(1.0, "Hello.")  # a new turn, on a clock of its own
    assert floor.words() == {"hello"}


def test_a_spotted_stop_made_of_the_robots_own_words_is_not_taken():
    from apprentice.speech.chat_io import spotted_taken
    from apprentice.speech.microphone import Utterance, words_of

    def spotted(order, over_robot, robot_says=""):
        return Utterance(np.zeros(0, np.int16), RATE, over_robot, spotted=order,
                         robot_words=words_of(robot_says))  # fmt: skip

    says_stop = "You can ask me for a recommendation, or say 'stop' at any time."
    assert not spotted_taken(spotted("stop", True, says_stop))  # the robot's own voice
    assert not spotted_taken(spotted("stop", True, "I have stopped. Shall I continue?"))
    assert not spotted_taken(spotted("stop stop", True, says_stop))
    assert not spotted_taken(spotted("stop the arm", True, says_stop))  # a "stop" heard long
    assert spotted_taken(spotted("halt", True, says_stop))
    assert spotted_taken(spotted("stop", True, "Shall we glue the bear or the rabbit today?"))
    assert spotted_taken(spotted("stop", False))  # outside the robot's turn: always


def test_an_utterance_running_on_past_the_robots_turn_is_cut_there():
    from apprentice.speech.microphone import _split_at_turn

    samples = np.arange(16000, dtype=np.int16)  # one second
    (whole,) = _split_at_turn(samples, 16000, 0)  # heard after the turn
    assert not whole.over_robot and whole.samples.size == 16000
    (robot,) = _split_at_turn(samples, 16000, 12000)  # 0.25 s left: too short to be a command
    assert robot.over_robot and robot.samples.size == 16000
    robot, operator = _split_at_turn(samples, 16000, 4000)
    assert robot.over_robot and not operator.over_robot
    assert np.array_equal(np.concatenate([robot.samples, operator.samples]), samples)
    assert operator.samples[0] == 4000


def test_during_the_robots_turn_only_a_stop_order_is_taken():
    from apprentice.speech.chat_io import taken
    from apprentice.speech.pipeline import Understanding

    def heard(text, intent):
        return Understanding(None, text, text, False, intent and {"intent": intent, "slots": {}})

    stop, okay, nothing = heard("stop", "stop"), heard("okay", "affirm"), heard("", None)
    assert taken(stop, over_robot=True) and taken(stop, over_robot=False)
    assert taken(okay, over_robot=False) and not taken(okay, over_robot=True)
    assert not taken(nothing, over_robot=True)


def test_a_stop_heard_by_the_spotter_and_the_recogniser_is_one_order():
    from apprentice.speech.microphone import StopOrders, Utterance

    def heard(start, end, spotted=""):
        return Utterance(np.zeros(0, np.int16), RATE, spotted=spotted, start_s=start, end_s=end)

    # the spotter's stretch ends when it judged it (0.2-0.3 s after the speech), the
    # end-pointer's a few frames off its start: the same words
    stops = StopOrders()
    assert stops.first(heard(1.02, 2.0, spotted="stop the robot"))
    assert not stops.first(heard(0.96, 1.75))  # the recogniser's "stop the robot"
    assert stops.first(heard(2.75, 3.1))  # a second stop, after a pause: an order again
    assert not stops.first(heard(2.7, 3.4, spotted="stop"))  # ... spotted after it, once
    # a busy machine: the recogniser's first, the spotter's late, and then a later stop
    stops = StopOrders()
    assert stops.first(heard(5.0, 5.6)) and not stops.first(heard(5.05, 6.0, spotted="stop"))
    assert stops.first(heard(7.0, 7.5, spotted="halt"))


def test_a_spoken_stop_reaches_the_chat_once(tmp_path, synth):
    """The spotter hands a stop over at once and the recogniser hears the same words later:
    the chat takes one order per stop said, whichever comes first (the microphone's reader,
    here ALSA's file plugin, is not paced by a sound card: the spotter's thread falls behind the
    end-pointer, which made the two arrive in either order)."""
    said = ["stop the robot", "glue the head", "stop"]
    env, _ = _sound_card(tmp_path / "home", _speech(said, synth)[0])
    code = (
        "import asyncio, io\n"
        "from apprentice.speech.chat_io import SpeechInput\n"
        "from apprentice.speech.microphone import Microphone\n"
        "from apprentice.speech.pipeline import SpeechPipeline\n"
        "async def main():\n"
        "    source = SpeechInput(SpeechPipeline(search='grammar'), echo=io.StringIO(),\n"
        "                         microphone=Microphone(vad='silero', spotter=True))\n"
        "    lines = []\n"
        "    async def take():\n"
        "        async for line in source.lines():\n"
        "            lines.append(line)\n"
        "    try:\n"
        "        await asyncio.wait_for(take(), 14)\n"
        "    except TimeoutError:\n"
        "        pass\n"
        "    print('\\n'.join(lines))\n"
        "asyncio.run(main())\n"
    )
    lines = _python(code, env)
    stops = [line for line in lines if "stop" in line or "halt" in line]
    assert stops == ["stop the robot", "stop"], lines


def _spoken(text: str, synth) -> np.ndarray:
    """``text`` by ``synth``, 16 kHz, without the silence before and after the speech."""
    x = speak(text, synth.voice, synth)
    loud = np.nonzero(np.abs(x) > 0.01 * np.abs(x).max())[0]
    return x[loud[0] : loud[-1] + 1]


#: A long command: Whisper takes over a second to recognise it on 2 cores.
LONG_COMMAND = (
    "glue the head of the rabbit at twenty millimetres per second in point mode with glue "
    "points ten millimetres apart and then glue the body of the bear at fifteen millimetres "
    "per second in continuous mode and then the outline of the rabbit at ten millimetres per "
    "second"
)


@pytest.mark.slow
def test_a_stop_spotted_during_a_recognition_is_taken_at_once(tmp_path, synth):
    """The operator says "stop" right after a long command, while Whisper is still
    recognising the command: the spotted stop reaches the dialogue at once, not after the
    recognition (before, the chat's loop waited for each recognition, and the stop behind it),
    and the command, said before the stop and understood after it, is not taken.

    Whether Whisper is still at work when the spotter, on a thread of its own, reaches the
    stop depends on the machine's load (a quiet CI machine once recognised the command first),
    so the test's pipeline hands the long command's recognition back only once the stop has
    reached the dialogue: a chat that waited for the recognition would never get there (the
    wait gives up after 20 s) and print the recognition before the stop."""
    rng = np.random.default_rng(5)
    command, stop = _spoken(LONG_COMMAND, synth), _spoken("stop", synth)
    recorded = np.concatenate([_room(1.0, rng), command, _room(0.35, rng), stop,
                               _room(60.0, rng)])  # fmt: skip
    recorded += 1e-3 * rng.standard_normal(recorded.size)
    env, _ = _sound_card(tmp_path / "home", recorded)
    seconds = (recorded.size / RATE - 60.0) + 8.0  # the speech, and time to recognise it
    code = (
        "import asyncio, io, logging, sys, threading\n"
        "import numpy as np\n"
        "logging.basicConfig(level=logging.INFO, stream=sys.stderr)\n"
        "from apprentice.speech.chat_io import SpeechInput\n"
        "from apprentice.speech.microphone import Microphone\n"
        "from apprentice.speech.pipeline import SpeechPipeline\n"
        "class Echo(io.StringIO):\n"
        "    spotted = threading.Event()\n"
        "    def write(self, text):\n"
        "        if 'spotted' in text:\n"
        "            self.spotted.set()\n"
        "        return super().write(text)\n"
        "class AfterTheStop(SpeechPipeline):\n"
        "    def understand(self, samples, rate):\n"
        "        result = super().understand(samples, rate)\n"
        "        if samples.size > 5 * rate:  # the long command\n"
        "            Echo.spotted.wait(20)\n"
        "        return result\n"
        "async def main():\n"
        "    pipeline = AfterTheStop(search='whisper')\n"
        "    pipeline.understand(0.01 * np.sin(np.arange(16000.0)), 16000)  # loads Whisper\n"
        "    echo = Echo()\n"
        "    source = SpeechInput(pipeline, echo=echo,\n"
        "                         microphone=Microphone(vad='silero', spotter=True))\n"
        "    async def take():\n"
        "        async for line in source.lines():\n"
        "            echo.write(f'line: {line}\\n')\n"
        "    try:\n"
        f"        await asyncio.wait_for(take(), {seconds:.1f})\n"
        "    except TimeoutError:\n"
        "        pass\n"
        "    print(echo.getvalue())\n"
        "asyncio.run(main())\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=180, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line]
    assert lines == ["(listening)", "operator (spotted): stop", "line: stop"], proc.stderr
    assert "said before the stop spotted after it: 'glue the head" in proc.stderr, proc.stderr


def test_a_missing_microphone_is_named(tmp_path):
    env, _ = _sound_card(tmp_path / "home", None)  # the device plays but records nothing
    proc = _apprentice(["listen", "--microphone", "--device", "no such microphone"], env)
    assert proc.returncode == 2
    assert "no input device 'no such microphone'" in proc.stderr


def test_say_plays_on_the_sound_device(tmp_path):
    env, played = _sound_card(tmp_path / "home", None)
    proc = _apprentice(["say", "the glue is ready"], env)
    assert proc.returncode == 0, proc.stderr
    samples = np.frombuffer(played.read_bytes(), dtype="<i2")
    assert samples.size > 0.5 * 22050  # espeak-ng speaks at 22.05 kHz; over half a second
    assert np.abs(samples).max() > 3000  # speech, not silence


@pytest.mark.slow
def test_chat_from_the_microphone(tmp_path, synth):
    """``apprentice chat --speech --microphone`` teaches the gluing task from what the
    microphone hears, the robot's voice comes out of the loudspeaker, and Ctrl-C ends it.

    ALSA's file plugin is not paced by a clock: the microphone's reader holds itself to the
    wall clock (it took in the whole file at once before, and answered "yes" while the robot
    was still taking the demonstration, before it had asked). The robot's voice is not heard
    back here, so ``--barge-in`` takes every line (the robot's turn is tested on its own
    above)."""
    env, played = _sound_card(tmp_path / "home", _speech(TEACHING_SESSION, synth)[0])
    chat = ChatProcess(["--speech", "--recogniser", "pocketsphinx", "--microphone", "--barge-in",
                        "--memory", "--time-scale",
                        "0", "--models", str(tmp_path / "models")], env, tmp_path / "chat.log",
                       limit=120)  # fmt: skip
    chat.wait_for("robot: I have learned to glue the bear")
    assert chat.interrupt() == 130, chat.transcript  # the operator presses Ctrl-C
    assert chat.heard() == TEACHING_SESSION, chat.transcript
    assert_in_order("".join(chat.lines), ("Teaching mode is on",
                                          "Do you want me to keep this demonstration",
                                          "I have learned to glue the bear"))  # fmt: skip
    assert played.stat().st_size > 22050 * 2 * 5  # more than five seconds of the robot's voice
