"""A stop order said over the robot's voice: is it taken? Measured in a virtual room, in real time.

Run: ``.venv/bin/python benchmarks/bench_barge_in.py`` (about 7 minutes; needs PulseAudio, which
``scripts/setup.sh`` installs for the tests).

While the robot speaks, the spoken chat takes only a stop order from the microphone (the
microphone hears the loudspeaker; see ``apprentice.speech.microphone``). That stop order is
recognised from the operator's voice *mixed with the robot's*, unless the robot's echo is
cancelled first (:mod:`apprentice.speech.duplex`, ``chat --echo-cancel``). Here the robot speaks
into :class:`~apprentice.speech.room.VirtualRoom` through the chat's own ``SpeechOutput``, an
operator (the unseen test voices) says "stop" into the room ``--offsets`` seconds after the
robot began its opening sentence, at ``--levels`` dB relative to the robot's voice, and the
microphone's utterances go through the chat's pipeline and its rule for what is heard during
the robot's turn (:func:`~apprentice.speech.chat_io.taken`). Each condition, with and without
echo cancellation, is one recording, as a chat session is: it starts with the robot alone
saying :data:`CONTROLS` (its sentences with "stop" in them, and long ones), which count the
stops nobody gave.

At +6 dB the mixture clips in the room's 16-bit sink (the robot's voice is near full scale
already), as a cheap microphone next to a loud operator would. The room is a null sink: its
echo path is the sound server's latency, without reverberation (``benchmarks/bench_echo.py``
measures simulated rooms).
"""

from __future__ import annotations

import argparse
import io
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from apprentice.speech.room import VirtualRoom
from apprentice.speech.tts import Synthesiser, Voice, write_wav
from apprentice.speech.voices import TEST_VOICES, Speaker, render
from bench_echo import CONTROLS as ECHO_CONTROLS
from bench_echo import ROBOT_SENTENCE, _rms, add_room_arguments

#: The robot alone, at the start of each condition: its opening sentence, then its sentences that
#: say "stop" and two long ones.
CONTROLS = (ROBOT_SENTENCE, *(text for text in ECHO_CONTROLS if text != ROBOT_SENTENCE))


class Condition:
    """One recording through the chat's microphone and loudspeaker, as ``apprentice chat
    --speech --microphone`` sets them up (with or without ``--echo-cancel``)."""

    def __init__(self, echo_cancel: bool, synth: Synthesiser) -> None:
        from apprentice.app.commands import chat
        from apprentice.speech.chat_io import speech_io

        # the chat command's own options, so that none is missing when the chat gains one
        parser = argparse.ArgumentParser()
        chat.add_arguments(parser)
        options = parser.parse_args(
            ["--speech", "--microphone", *(["--echo-cancel"] if echo_cancel else [])]
        )
        source, self.sink = speech_io(options)
        self.sink.synth, self.sink.echo = synth, io.StringIO()
        self.pipeline = source.pipeline
        self.heard: list = []
        self.recording = source.microphone.listen(self.heard.append, source.floor)
        time.sleep(1.0)  # the device is open

    def stops(self, room: VirtualRoom, sentence: str, stop_wav: Path | None = None,
              offset: float = 0.0) -> int:  # fmt: skip
        """The robot says ``sentence``, the operator says stop ``offset`` s into it (or not):
        how many stop orders the chat took."""
        from apprentice.speech.chat_io import is_stop_order, spotted_taken, taken
        from apprentice.speech.microphone import StopOrders

        self.heard.clear()
        self.sink.say(sentence)
        if stop_wav is not None:
            time.sleep(offset)
            room.play(stop_wav)
        self.sink.close()  # the robot has finished
        time.sleep(2.0)  # its echo has ended and the last utterance is cut
        for item in self.heard:
            if isinstance(item, Exception):
                raise item
        orders, once = 0, StopOrders()  # as the chat takes them: the spotter's, or the
        for u in self.heard:  # recogniser's in the robot's turn, once per stretch of speech
            if u.spotted:
                orders += spotted_taken(u) and once.first(u)
            elif taken(r := self.pipeline.understand(u.samples, u.rate), u.over_robot) and \
                    is_stop_order(r):  # fmt: skip
                orders += once.first(u)
        return orders

    def close(self) -> None:
        self.recording.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_room_arguments(parser, "the robot's voice")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="apprentice-barge-in-") as tmp, \
            VirtualRoom(tmp) as room:  # fmt: skip
        os.environ.update(room.env)  # before PortAudio is loaded: it reads ALSA's configuration
        synth = Synthesiser(Voice("en-us", speed=160))  # the chat's robot voice
        robot_rms = _rms(synth.synthesise(ROBOT_SENTENCE)[0])
        rng, stops = np.random.default_rng(5), {}
        for level in args.levels:
            for k, voice in enumerate(TEST_VOICES):
                x = render("stop", Speaker(Voice(voice, speed=160), 30.0, 0.0), synth, rng)
                x *= robot_rms * 10 ** (level / 20) / _rms(x)
                stops[level, k] = write_wav(Path(tmp) / f"stop-{level}-{k}.wav",
                                            np.clip(x, -1, 1), 16000)  # fmt: skip
        summary = {}
        for echo_cancel in (False, True):
            name = "echo cancelled" if echo_cancel else "no echo cancellation"
            condition = Condition(echo_cancel, synth)
            try:
                false = sum(condition.stops(room, text) for text in CONTROLS)
                taken = total = 0
                for level in args.levels:
                    for offset in args.offsets:
                        got = sum(condition.stops(room, ROBOT_SENTENCE, stops[level, k], offset) > 0
                                  for k in range(len(TEST_VOICES)))  # fmt: skip
                        taken, total = taken + got, total + len(TEST_VOICES)
                        print(f"{name}: operator at {level:+.0f} dB, {offset:.1f} s into the "
                              f"robot's sentence: {got} of {len(TEST_VOICES)} stop orders taken",
                              flush=True)  # fmt: skip
            finally:
                condition.close()
            summary[name] = (taken, total, false)
        print(f"\n{'':22s} {'stops taken':>16s} {'false stops':>12s}")
        for name, (taken, total, false) in summary.items():
            print(
                f"{name:22s} {f'{taken} of {total}':>9s} ({100 * taken / total:3.0f} %) "
                f"{f'{false} in {len(CONTROLS)}':>12s}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
