"""A stop order said over the robot's voice, with and without echo cancellation, in simulated rooms.

Run: ``.venv/bin/python benchmarks/bench_echo.py`` (about 4 minutes).

The microphone hears the robot's loudspeaker through the room; the operator (the unseen test
voices) says "stop" ``--offsets`` seconds into the robot's opening sentence, at ``--levels`` dB
relative to the robot's voice at the microphone. Each trial has a room of its own: an impulse
response of exponentially decaying noise after the direct sound (Polack's statistical model),
RT60 drawn from 0.2-0.6 s and the loudspeaker-to-microphone delay (device latency and distance)
from 10-80 ms, with a -60 dBFS noise floor. What the microphone records is cut into utterances
by pocketsphinx's endpointer and each goes through the chat's pipeline; a trial counts when a
stop order is understood (everything here is heard during the robot's turn, so only a stop
order would be taken). Three front ends, side by side on the same recordings:

``none``
    the recording as it is (what the chat does today);
``cancelled (cold)``
    :class:`~apprentice.speech.echo.EchoCanceller` started with the sentence;
``cancelled (session)``
    the canceller after it has heard the robot say :data:`CONTROLS` in the same room (as in a
    session, where it runs from the first sentence on).

False stops: the robot alone saying :data:`CONTROLS` (three of them contain "stop") in every
room, through each front end. The canceller's CPU cost is printed as a real-time factor.

The stop spotter (:class:`~apprentice.speech.spotter.StopSpotter`, one per front end, running
through the whole benchmark as in a session) hears the same recordings: its stops taken and
false stops, as the chat took them before (every spotted stop) and as it takes them now
(:func:`~apprentice.speech.chat_io.spotted_taken`: not a stop with a stop word the robot is
saying at about that time). Its stops are counted a second time with the operator's "stop"
said over the robot's sentence that ends "or say 'stop' at any time" (:data:`SAYS_STOP`).
Offline, with the canceller the chat runs (``benchmarks/bench_barge_in.py`` measures the chat's
own audio path in real time, in a room without reverberation).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from apprentice.speech import audio
from apprentice.speech.chat_io import is_stop_order
from apprentice.speech.echo import EchoCanceller
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.tts import Synthesiser, Voice
from apprentice.speech.voices import TEST_VOICES, Speaker, render

RATE = audio.TARGET_RATE
#: Samples per canceller and endpointer frame (30 ms).
FRAME = 480
#: What the robot says when the operator says stop (its opening sentence).
ROBOT_SENTENCE = "Hello, I am ready to help. Shall we glue the bear or the rabbit today?"
#: The robot alone: its sentences that say "stop", and two long ones.
CONTROLS = (
    "Teaching mode is on: I am compliant now. Guide my glue head along the path, and say "
    "'stop teaching' when you are done.",
    "I have stopped. Say 'restart' to try again or 'reconfigure' to change the task.",
    "You can tell me what to glue and how, ask me for a recommendation, teach me a new task, "
    "re-teach one part of it, or say 'stop' at any time.",
    "For point gluing on wood I recommend a speed of 15 millimetres per second and glue points "
    "10 millimetres apart. Shall I use that?",
    ROBOT_SENTENCE,
)
FRONT_ENDS = ("none", "cancelled (cold)", "cancelled (session)")
#: The robot's sentence that says "stop", over which the operator's stop is counted apart.
SAYS_STOP = CONTROLS[2]


def room_response(rng: np.random.Generator) -> np.ndarray:
    """A loudspeaker-to-microphone impulse response, shape (n_taps,), unit energy: a delay of
    10-80 ms, the direct sound, then noise decaying by 60 dB in RT60 = 0.2-0.6 s."""
    rt60, delay = rng.uniform(0.2, 0.6), rng.uniform(0.01, 0.08)
    t = np.arange(int(0.5 * RATE)) / RATE
    h = 0.3 * rng.standard_normal(t.size) * np.exp(-6.9 * t / rt60)
    h[0] = 1.0
    h = np.concatenate([np.zeros(int(delay * RATE)), h])
    return h / np.sqrt(np.sum(h * h))


def _rms(x: np.ndarray) -> float:
    voiced = x[np.abs(x) > 1e-3]
    return float(np.sqrt(np.mean(voiced * voiced)))


def recording(robot: np.ndarray, h: np.ndarray, rng: np.random.Generator,
              operator: np.ndarray | None = None, offset: float = 0.0,
              level_db: float = 0.0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """What the microphone records (int16) and what the loudspeaker was given (int16), both
    shape (n,) with n a multiple of :data:`FRAME`: half a second of room, the robot's sentence
    and its echo, the operator from ``offset`` s into the sentence, a second of room."""
    pad = np.zeros(RATE // 2, np.float32)
    echo = np.convolve(robot, h)
    mic = np.concatenate([pad, echo, np.zeros(RATE, np.float32)])
    if operator is not None:
        x = operator * _rms(echo) * 10 ** (level_db / 20) / _rms(operator)
        i = pad.size + int(offset * RATE)
        mic[i : i + x.size] += x[: mic.size - i]
    mic += 1e-3 * rng.standard_normal(mic.size)
    played = np.zeros(mic.size, np.float32)
    played[pad.size : pad.size + robot.size] = robot
    n = mic.size // FRAME * FRAME
    as_pcm = lambda x: np.frombuffer(audio.to_pcm16(np.clip(x[:n], -1, 1)), np.int16)  # noqa: E731
    return as_pcm(mic), as_pcm(played)


def cancel(canceller: EchoCanceller, mic: np.ndarray, played: np.ndarray) -> np.ndarray:
    """The recording through the canceller, frame by frame, shape (n,) int16."""
    return np.concatenate([canceller.cancel(mic[i : i + FRAME], played[i : i + FRAME])
                           for i in range(0, mic.size, FRAME)])  # fmt: skip


def stop_orders(pipeline: SpeechPipeline, samples: np.ndarray) -> int:
    """How many of the utterances the endpointer cuts from ``samples`` are stop orders."""
    from pocketsphinx import Endpointer

    endpointer = Endpointer(window=0.3, sample_rate=RATE)
    size = endpointer.frame_bytes
    pcm, speech, stops = samples.tobytes(), [], 0
    for i in range(0, len(pcm) - size + 1, size):
        out = endpointer.process(pcm[i : i + size])
        if out is not None:
            speech.append(np.frombuffer(out, np.int16))
        if speech and not endpointer.in_speech:
            stops += is_stop_order(pipeline.understand(np.concatenate(speech), RATE))
            speech = []
    if speech:
        stops += is_stop_order(pipeline.understand(np.concatenate(speech), RATE))
    return stops


class Spotting:
    """A stop spotter that runs all through the benchmark, as in a session; its stops counted
    as the chat took them before (``"every"``) and takes them now (``"rule"``:
    :func:`~apprentice.speech.chat_io.spotted_taken`, all of it heard during the robot's
    turn)."""

    def __init__(self) -> None:
        from apprentice.speech.spotter import StopSpotter

        self.spotter = StopSpotter()

    def stops(self, samples: np.ndarray, robot_text: str, robot_s: float) -> dict[str, int]:
        """Spotted stops in a recording (int16) in which the robot says ``robot_text``,
        ``robot_s`` long, from half a second on (:func:`recording`); its words timed as the
        chat's :class:`~apprentice.speech.microphone.HalfDuplex` times them."""
        from apprentice.speech.chat_io import spotted_taken
        from apprentice.speech.microphone import HalfDuplex, Utterance

        n, found = self.spotter.frame, {"every": 0, "rule": 0}
        floor, said = HalfDuplex(), []
        for i in range(0, samples.size - n + 1, n):
            if i == RATE // 2 // n * n:
                floor.robot_speaks(robot_s, robot_text)
            said.append((self.spotter.now, floor.words()))
            floor.robot_turn(n / RATE)
            out = self.spotter.process(samples[i : i + n])
            if out is not None:
                words = frozenset().union(*(w for t, w in said if t >= out.start_s))
                heard = Utterance(np.zeros(0, np.int16), RATE, over_robot=True,
                                  spotted=out.text, robot_words=words)  # fmt: skip
                found["every"] += 1
                found["rule"] += spotted_taken(heard)
        return found


def add_room_arguments(parser: argparse.ArgumentParser, relative_to: str) -> None:
    """The trials' ``--offsets`` and ``--levels``, shared with ``bench_barge_in``.

    ``relative_to`` names what the operator's level is measured against (the robot's voice, or
    its echo).
    """
    parser.add_argument(
        "--offsets",
        type=float,
        nargs="+",
        default=[0.5, 2.0, 3.5],
        help="seconds after the robot began that the operator says stop",
    )
    parser.add_argument(
        "--levels",
        type=float,
        nargs="+",
        default=[0.0, 6.0],
        help=f"the operator's level relative to {relative_to}, in dB",
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_room_arguments(parser, "the robot's echo")
    parser.add_argument("--seed", type=int, default=7, help="rooms and noise (default 7)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    synth, pipeline = Synthesiser(Voice("en-us", speed=160)), SpeechPipeline()
    robot = audio.to_mono_16k(*synth.synthesise(ROBOT_SENTENCE))
    controls = [audio.to_mono_16k(*synth.synthesise(text)) for text in CONTROLS]
    taken = {(name, level): 0 for name in FRONT_ENDS for level in args.levels}
    false = dict.fromkeys(FRONT_ENDS, 0)
    spotters = {name: Spotting() for name in FRONT_ENDS}
    spotted = {(name, what, rule): 0 for name in FRONT_ENDS for rule in ("every", "rule")
               for what in ("taken", "taken over 'stop'", "false")}  # fmt: skip
    says_stop = audio.to_mono_16k(*synth.synthesise(SAYS_STOP))
    over_stop_rng = np.random.default_rng(args.seed + 1)
    cancel_cpu = audio_s = 0.0
    trials = [(level, k, offset) for level in args.levels for k in range(len(TEST_VOICES))
              for offset in args.offsets]  # fmt: skip

    def count(what: str, name: str, samples: np.ndarray, text: str, robot_s: float,
              limit: int = 99) -> None:  # fmt: skip
        for rule, n in spotters[name].stops(samples, text, robot_s).items():
            spotted[name, what, rule] += min(n, limit)

    for level, k, offset in tqdm(trials, desc="trials", unit="trial"):
        h = room_response(rng)
        session = EchoCanceller(FRAME, RATE)
        for text, sentence in zip(CONTROLS, controls, strict=True):  # the robot alone, earlier
            mic, played = recording(sentence, h, rng)
            c0 = time.process_time()
            out = cancel(session, mic, played)
            cancel_cpu, audio_s = cancel_cpu + time.process_time() - c0, audio_s + mic.size / RATE
            if offset == args.offsets[0]:  # each room's controls counted once
                cold = cancel(EchoCanceller(FRAME, RATE), mic, played)
                false["none"] += stop_orders(pipeline, mic)
                false["cancelled (cold)"] += stop_orders(pipeline, cold)
                false["cancelled (session)"] += stop_orders(pipeline, out)
                for name, samples in (("none", mic), ("cancelled (cold)", cold),
                                      ("cancelled (session)", out)):  # fmt: skip
                    count("false", name, samples, text, sentence.size / RATE)
        voice = Speaker(Voice(TEST_VOICES[k], speed=160), 30.0, 0.0)
        stop = render("stop", voice, synth, rng)
        for robot_text, robot_voice, what, noise in (
            (ROBOT_SENTENCE, robot, "taken", rng),
            (SAYS_STOP, says_stop, "taken over 'stop'", over_stop_rng),  # the others' as before
        ):
            mic, played = recording(robot_voice, h, noise, stop, offset, level)
            fronts = {"none": mic,
                      "cancelled (cold)": cancel(EchoCanceller(FRAME, RATE), mic, played),
                      "cancelled (session)": cancel(session, mic, played)}  # fmt: skip
            for name, samples in fronts.items():
                if what == "taken":
                    taken[name, level] += stop_orders(pipeline, samples) > 0
                count(what, name, samples, robot_text, robot_voice.size / RATE, limit=1)
    per_level = len(TEST_VOICES) * len(args.offsets)
    rooms = len(args.levels) * len(TEST_VOICES)
    header = "".join(f"{f'at {level:+.0f} dB':>12s}" for level in args.levels)
    print(
        f"\nstop orders taken over the robot's voice ({per_level} per level), and false stops "
        f"(the robot alone, {len(CONTROLS)} sentences in each of {rooms} rooms):"
    )
    print(f"{'front end':22s}{header}{'total':>12s}{'false stops':>14s}")
    for name in FRONT_ENDS:
        cells = "".join(f"{taken[name, level]:>12d}" for level in args.levels)
        total = sum(taken[name, level] for level in args.levels)
        print(
            f"{name:22s}{cells}{f'{total} of {per_level * len(args.levels)}':>12s}"
            f"{false[name]:>14d}"
        )
    print(f"\nthe stop spotter: stops taken over the robot's opening sentence, over its sentence "
          f"that says 'stop' ({per_level * len(args.levels)} each), false stops (robot alone); "
          "as the chat took spotted stops before (every one) and now (not one with a stop word "
          "the robot was saying then):")  # fmt: skip
    print(f"{'front end':22s}{'rule':>8s}{'taken':>8s}{'over stop':>11s}{'false stops':>13s}")
    for name in FRONT_ENDS:
        for rule in ("every", "rule"):
            print(f"{name:22s}{'before' if rule == 'every' else 'now':>8s}"
                  f"{spotted[name, 'taken', rule]:>8d}"
                  f"{spotted[name, 'taken over ' + repr('stop'), rule]:>11d}"
                  f"{spotted[name, 'false', rule]:>13d}")  # fmt: skip
    print(
        f"\ncanceller CPU real-time factor: {cancel_cpu / audio_s:.3f} "
        f"(tail {EchoCanceller(FRAME, RATE).tail_s} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
