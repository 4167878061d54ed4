"""A stop order said over the robot's voice: is it taken? Measured in a virtual room, in real time.

Run: ``.venv/bin/python benchmarks/bench_barge_in.py`` (about 3 minutes; needs PulseAudio, which
``scripts/setup.sh`` installs for the tests).

While the robot speaks, the spoken chat takes only a stop order from the microphone (the
microphone hears the loudspeaker; see ``apprentice.speech.microphone``). That stop order is then
recognised from the operator's voice *mixed with the robot's*. Here the robot says its opening
sentence into :class:`~apprentice.speech.room.VirtualRoom` through the chat's own
``SpeechOutput``, an operator (the unseen test voices) says "stop" into the room ``--offsets``
seconds after the robot began, at ``--levels`` dB relative to the robot's voice, and the
microphone's utterances go through the chat's pipeline. Printed: how many of the stop orders
were taken, per offset and level, and how many control trials (the robot alone) produced a stop
the operator never gave. At +6 dB the mixture clips in the room's 16-bit sink (the robot's
voice is near full scale already), as a cheap microphone next to a loud operator would.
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

#: What the robot says at the start of a session (the longest sentence it says often).
ROBOT_SENTENCE = "Hello, I am ready to help. Shall we glue the bear or the rabbit today?"


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x[np.abs(x) > 1e-3]))))


def trial(room, floor, microphone, sink, pipeline, stop_wav: Path | None, offset: float) -> bool:
    """One robot sentence, with the operator's stop at ``offset`` s (or none); whether a stop
    order was taken from the microphone."""
    from apprentice.speech.chat_io import is_stop_order

    heard = []
    recording = microphone.listen(heard.append, floor)
    time.sleep(0.5)  # the device is open
    sink.say(ROBOT_SENTENCE)
    if stop_wav is not None:
        time.sleep(offset)
        room.play(stop_wav)
    sink.close()  # the robot has finished
    room.wait_until_quiet(for_s=1.5)
    recording.stop()
    for item in heard:
        if isinstance(item, Exception):
            raise item
    # a stop order is taken in the robot's turn or out of it (chat_io.taken)
    return any(is_stop_order(pipeline.understand(u.samples, u.rate)) for u in heard)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--offsets", type=float, nargs="+", default=[0.5, 2.0, 3.5],
                        help="seconds after the robot began that the operator says stop")
    parser.add_argument("--levels", type=float, nargs="+", default=[0.0, 6.0],
                        help="the operator's level relative to the robot's voice, in dB")
    parser.add_argument("--controls", type=int, default=3,
                        help="trials with the robot alone (default 3)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="apprentice-barge-in-") as tmp, \
            VirtualRoom(tmp) as room:  # fmt: skip
        os.environ.update(room.env)  # before PortAudio is loaded: it reads ALSA's configuration
        from apprentice.speech.chat_io import SpeechOutput
        from apprentice.speech.microphone import HalfDuplex, Microphone
        from apprentice.speech.pipeline import SpeechPipeline

        synth = Synthesiser(Voice("en-us", speed=160))  # the chat's robot voice
        robot_rms = _rms(synth.synthesise(ROBOT_SENTENCE)[0])
        rng = np.random.default_rng(5)
        floor, pipeline = HalfDuplex(), SpeechPipeline()
        microphone = Microphone()
        sink = SpeechOutput(synth, echo=io.StringIO(), floor=floor)  # not printed
        rows = []
        for level in args.levels:
            for offset in args.offsets:
                taken = 0
                for k, voice in enumerate(TEST_VOICES):
                    speaker = Speaker(Voice(voice, speed=160), 30.0, 0.0)
                    x = render("stop", speaker, synth, rng)
                    x *= robot_rms * 10 ** (level / 20) / _rms(x)
                    wav = write_wav(Path(tmp) / f"stop-{k}.wav", np.clip(x, -1, 1), 16000)
                    taken += trial(room, floor, microphone, sink, pipeline, wav, offset)
                rows.append((level, offset, taken, len(TEST_VOICES)))
                print(f"operator at {level:+.0f} dB, {offset:.1f} s into the robot's sentence: "
                      f"{taken} of {len(TEST_VOICES)} stop orders taken", flush=True)
        false = sum(trial(room, floor, microphone, sink, pipeline, None, 0.0)
                    for _ in range(args.controls))  # fmt: skip
        taken = sum(r[2] for r in rows)
        total = sum(r[3] for r in rows)
        print(f"\nstop orders said over the robot's voice and taken: {taken} of {total} "
              f"({100 * taken / total:.0f} %)")
        print(f"stops with the robot speaking alone (false stops): {false} of {args.controls}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
