"""Spoken input and output for ``apprentice chat --speech``.

:class:`SpeechInput` turns recordings into operator lines: it reads WAV file paths, one per line,
from stdin (``ls session/*.wav | apprentice chat --speech``), or records from the microphone
(:class:`~apprentice.speech.microphone.Microphone`) with ``--microphone``, or by default when
stdin is a terminal and an input device exists; from the microphone, a stop order heard by the
keyword spotter (:mod:`apprentice.speech.spotter`) is handed to the dialogue at once, and the
recogniser's reading of the same words is not said twice. Each recording goes through
:class:`~apprentice.speech.pipeline.SpeechPipeline` (recognise, correct, snap) and the final
sentence is handed to the dialogue.

:class:`SpeechOutput` speaks the robot's sentences: on the sound device where one exists,
otherwise into numbered WAV files (``robot-001.wav``, ...) in ``$APPRENTICE_SPEECH_OUT`` (default
``speech-out/`` under the apprentice's home, :func:`apprentice.home.default_home`, never the
current directory), printing each sentence as well.
"""

from __future__ import annotations

import asyncio
import logging
import os
import queue
import sys
import threading
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import TextIO

from apprentice.home import default_home
from apprentice.speech.asr import NOTHING_HEARD
from apprentice.speech.device import AudioDeviceError, available, play
from apprentice.speech.duplex import DUPLEX_LATENCY_S, DuplexAudio
from apprentice.speech.microphone import HalfDuplex, Microphone, StopOrders, Utterance
from apprentice.speech.pipeline import NOT_CAUGHT, SpeechPipeline, Understanding
from apprentice.speech.tts import Synthesiser, Voice
from apprentice.speech.whisper import second_opinion_of

__all__ = ["SpeechInput", "SpeechOutput", "is_stop_order", "speech_io", "spotted_taken", "taken"]

log = logging.getLogger(__name__)

#: Environment variable naming the directory the robot's speech is written to.
OUT_ENV = "APPRENTICE_SPEECH_OUT"


class SpeechInput:
    """Operator lines from recordings (see the module docstring).

    Parameters
    ----------
    pipeline : SpeechPipeline, optional
        Recogniser, corrector and snapper.
    paths : TextIO, optional
        Where WAV paths are read from, one per line (default stdin).
    echo : TextIO, optional
        Where what was heard is printed (default stdout).
    microphone : bool or Microphone, optional
        Record from the microphone (``True``: the default input device); default: when one is
        available and ``paths`` is a terminal.
    floor : HalfDuplex, optional
        The robot's turn (shared with the :class:`SpeechOutput`): from what the microphone hears
        during it only a stop order is taken (:func:`taken`).
    ask_again : callable, optional
        Called with :data:`~apprentice.speech.pipeline.NOT_CAUGHT` when the pipeline was not
        sure what it heard (the robot says it; :func:`speech_io` wires the loudspeaker).
    """

    def __init__(self, pipeline: SpeechPipeline | None = None, paths: TextIO | None = None,
                 echo: TextIO | None = None, microphone: bool | Microphone | None = None,
                 floor: HalfDuplex | None = None,
                 ask_again: Callable[[str], None] | None = None) -> None:  # fmt: skip
        self.ask_again = ask_again
        self.pipeline = pipeline or SpeechPipeline()
        self.paths = paths or sys.stdin
        self.echo = echo or sys.stdout
        if microphone is None:
            microphone = available("input") and self.paths.isatty()
        if microphone is True:
            microphone = Microphone()
        self.microphone: Microphone | None = microphone or None
        #: Recordings read from files are a script: the dialogue should let the robot finish
        #: before the next line (a live microphone speaks whenever the operator does).
        self.wait_for_robot = self.microphone is None
        self.floor = floor

    def hear(self, path: str) -> str | None:
        """The sentence understood from one recording, or None (with a message) if none."""
        try:
            result = self.pipeline.understand_file(path.strip())
        except (FileNotFoundError, ValueError) as exc:
            print(f"(cannot listen to {path.strip()!r}: {exc})", file=self.echo, flush=True)
            return None
        return self._heard(result)

    def _heard(self, result: Understanding) -> str | None:
        if result.refused:
            heard = result.corrected or result.recognition.text
            print(f"(not sure: heard {heard!r}, confidence {result.confidence:.2f})",
                  file=self.echo, flush=True)  # fmt: skip
            if self.ask_again is not None:
                self.ask_again(NOT_CAUGHT + ".")
            return None
        if not result.text:
            print(f"({NOTHING_HEARD})", file=self.echo, flush=True)
            return None
        print(f"operator (heard): {result.text}", file=self.echo, flush=True)
        return result.text

    async def lines(self) -> AsyncIterator[str]:
        """Understood sentences, one per recording, until the input ends.

        Raises
        ------
        AudioDeviceError
            From the microphone: no input device, or it cannot record as the recogniser needs.
        """
        if self.microphone is not None:
            async for text in self._microphone(self.microphone):
                yield text
            return
        while True:
            line = await asyncio.to_thread(self.paths.readline)
            if not line:
                return
            if line.strip() and not line.lstrip().startswith("#"):
                heard = await asyncio.to_thread(self.hear, line)
                if heard:
                    yield heard

    async def _microphone(self, microphone: Microphone) -> AsyncIterator[str]:
        """Lines from the microphone: a spotted stop order at once, even while an earlier
        utterance is being recognised (recognitions run one at a time in a task of their own);
        an utterance said before a stop and still being recognised when it was taken is
        dropped, as the stop came after it (a "yes" recognised after the stop would start
        what the operator stopped)."""
        loop = asyncio.get_running_loop()
        heard: asyncio.Queue = asyncio.Queue()  # from the microphone, and recognitions done
        waiting: asyncio.Queue = asyncio.Queue()  # the end-pointer's utterances to recognise

        def hand_over(item) -> None:  # runs in the microphone's thread
            loop.call_soon_threadsafe(heard.put_nowait, item)

        async def recognise() -> None:
            while True:
                item = await waiting.get()
                try:
                    result = await asyncio.to_thread(self.pipeline.understand, item.samples,
                                                     item.rate)  # fmt: skip
                except Exception as exc:  # raised by lines(), as before
                    heard.put_nowait(exc)
                    return
                heard.put_nowait((item, result))

        recording = microphone.listen(hand_over, self.floor)
        recogniser = asyncio.create_task(recognise())
        stops = StopOrders()  # the spotter's and the recogniser's stop are one order
        stopped_at = -1.0  # where the last spotted stop began, s of the recording
        print("(listening)", file=self.echo, flush=True)
        try:
            while True:
                item = await heard.get()
                if isinstance(item, Exception):
                    raise item
                if isinstance(item, tuple):  # a recognition done
                    utterance, result = item
                    text = self._recognised(utterance, result, stops, stopped_at)
                    if text:
                        yield text
                elif item.spotted:  # the stop spotter's: handed over before any recognition
                    if not spotted_taken(item):
                        log.info("not taken, the robot's own words heard while it spoke: %r",
                                 item.spotted)  # fmt: skip
                        continue
                    if not stops.first(item):
                        log.info("stop order %r taken already from the recogniser", item.spotted)
                        continue
                    stopped_at = max(stopped_at, item.start_s)
                    print(f"operator (spotted): {item.spotted}", file=self.echo, flush=True)
                    yield item.spotted
                else:
                    waiting.put_nowait(item)
        finally:
            recogniser.cancel()
            recording.stop()

    def _recognised(self, item: Utterance, result: Understanding, stops: StopOrders,
                    stopped_at: float) -> str | None:  # fmt: skip
        """The line of a recognised utterance of the microphone, or None if it is not taken:
        a stop order taken already, speech that ended before a spotted stop (``stopped_at``, s
        of the recording), or what was heard during the robot's turn and is no stop order."""
        if is_stop_order(result) and not stops.first(item):
            log.info("stop order %r taken already from the spotter", result.text)
            return None
        if item.end_s <= stopped_at:
            log.info("not taken, said before the stop spotted after it: %r",
                     result.text or result.recognition.text)  # fmt: skip
            return None
        if not taken(result, item.over_robot):
            log.info("not taken, heard while the robot spoke: %r", result.text)
            return None
        return self._heard(result)


def is_stop_order(result: Understanding) -> bool:
    """Whether ``result`` is an order to stop."""
    return result.frame is not None and result.frame.get("intent") == "stop"


def spotted_taken(item: Utterance) -> bool:
    """Whether the chat takes a stop order the spotter heard: not one heard during the robot's
    turn with a stop word in it that the robot was saying at about that time, or that begins a
    word it was saying (:attr:`~apprentice.speech.microphone.Utterance.robot_words`: "stop" in
    "or say 'stop' at any time", "I have stopped"; the spotter may hear a "stop" as "stop the
    arm"): that is most likely the robot's own voice (a needless stop). An operator's stop
    said over those words of the robot is left to the recogniser."""
    from apprentice.speech.spotter import STOP_WORDS

    said = item.robot_words if item.over_robot else frozenset()
    return not any(w.startswith(word) for word in item.spotted.split() if word in STOP_WORDS
                   for w in said)  # fmt: skip


def taken(result: Understanding, over_robot: bool) -> bool:
    """Whether the chat takes what the microphone heard: all of it outside the robot's turn,
    only a stop order during it (then it is most likely the robot's own voice; a stop order is
    taken, though one said over the robot's voice is rarely recognised, see docs/speech.md)."""
    return not over_robot or is_stop_order(result)


class SpeechOutput:
    """Speaks the robot's sentences (see the module docstring).

    On the sound device the sentences are played one after the other by a thread of their own
    (the dialogue goes on meanwhile); :meth:`close` waits until the last one has been played.

    Parameters
    ----------
    synth : Synthesiser, optional
    out_dir : path, optional
        Where WAV files go when there is no sound device.
    echo : TextIO, optional
        Where the sentences are printed (default stdout).
    floor : HalfDuplex, optional
        Told how long each sentence on the sound device lasts (the robot's turn), as it
        begins to play.
    duplex : DuplexAudio, optional
        Play on the microphone's duplex stream, which cancels the robot's echo (instead of on
        an output stream of its own).
    """

    def __init__(self, synth: Synthesiser | None = None, out_dir: str | os.PathLike | None = None,
                 echo: TextIO | None = None, floor: HalfDuplex | None = None,
                 duplex: DuplexAudio | None = None) -> None:  # fmt: skip
        self.synth = synth or Synthesiser(Voice("en-us", speed=160))
        self.out_dir = Path(out_dir or os.environ.get(OUT_ENV) or default_home() / "speech-out")
        self.echo = echo or sys.stdout
        self.floor = floor
        self.duplex = duplex
        self.count = 0
        self._device: bool | None = None  # unknown until the first sentence
        self._playlist: queue.Queue = queue.Queue()
        self._player: threading.Thread | None = None

    def say(self, text: str) -> None:
        """Speak one sentence; a failing synthesiser never stops the dialogue."""
        print(f"robot: {text}", file=self.echo, flush=True)
        self.count += 1
        try:
            if self._on_device():
                samples, rate = self.synth.synthesise(text)
                self._playlist.put((samples, rate, text))
            else:
                self.synth.to_wav(text, self.out_dir / f"robot-{self.count:03d}.wav")
        except Exception as exc:  # the dialogue must go on without a voice
            log.error("could not speak %r: %s", text, exc)

    def close(self) -> None:
        """Wait until every sentence has been played."""
        if self._player is not None:
            self._playlist.put(None)
            self._player.join()
            self._player = None

    def _on_device(self) -> bool:
        """Whether to speak on the sound device (asked once), with the player started."""
        if self._device is None:
            self._device = self.duplex is not None or available("output")
            if not self._device:
                log.info("no sound device to speak on: writing WAV files to %s", self.out_dir)
        if self._device and self._player is None:
            self._player = threading.Thread(target=self._play, name="loudspeaker", daemon=True)
            self._player.start()
        return self._device

    def _play(self) -> None:
        """Play the sentences in turn; the floor is told of each as it begins to play (told
        when it was synthesised, a sentence queued behind another, or played late by a busy
        machine, would end the robot's turn before its voice did)."""
        player = play if self.duplex is None else self.duplex.play
        while (item := self._playlist.get()) is not None:
            samples, rate, text = item
            if self.floor is not None:
                self.floor.robot_speaks(samples.size / rate, text)
            try:
                player(samples, rate)
            except AudioDeviceError as exc:
                log.error("%s", exc)
            else:
                log.debug("played a sentence of %.1f s", samples.size / rate)


def speech_io(args) -> tuple[SpeechInput, SpeechOutput]:
    """Input and output of ``apprentice chat --speech``: recordings (or the microphone with
    ``--microphone``, or when stdin is a terminal and an input device exists), recognised with
    ``--speaker``'s transform; the robot's voice on the sound device or in WAV files. With the
    microphone and ``--echo-cancel``, the robot's voice and the room go through one duplex
    stream in a process of its own that cancels the robot's echo. While the robot speaks only a
    stop order is taken from the microphone, unless ``--barge-in``. The stop-order spotter runs
    on the microphone's stream unless ``--no-spotter``."""
    listening = args.microphone or (available("input") and sys.stdin.isatty())
    duplex = DuplexAudio(args.device) if listening and args.echo_cancel else None
    spotter = not getattr(args, "no_spotter", False)
    vad = getattr(args, "vad", "pocketsphinx")
    microphone = (
        Microphone(args.device, duplex=duplex, vad=vad, spotter=spotter) if listening else False
    )
    # the duplex stream's latency delays the robot's voice, and its echo, by about that much
    tail = HalfDuplex.tail + (DUPLEX_LATENCY_S if duplex is not None else 0.0)
    floor = None if args.barge_in else HalfDuplex(tail)
    # a speaker transform is pocketsphinx's
    pocketsphinx = args.recogniser == "pocketsphinx" or args.speaker
    if args.speaker and args.recogniser == "whisper":
        raise ValueError("--speaker is a pocketsphinx transform: use --recogniser pocketsphinx")
    search = "grammar" if pocketsphinx else "whisper"
    model = getattr(args, "whisper_model", "tiny.en")
    if pocketsphinx and model != "tiny.en":
        raise ValueError("--whisper-model is Whisper's: it does not go with pocketsphinx")
    sink = SpeechOutput(floor=floor, duplex=duplex)
    pipeline = SpeechPipeline(search=search, speaker=args.speaker, whisper_model=model,
                              second_opinion=second_opinion_of(args))  # fmt: skip
    source = SpeechInput(pipeline,
                         microphone=microphone, floor=floor, ask_again=sink.say)  # fmt: skip
    return source, sink
