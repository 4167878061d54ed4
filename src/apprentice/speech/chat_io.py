"""Spoken input and output for ``apprentice chat --speech``.

:class:`SpeechInput` turns recordings into operator lines: it reads WAV file paths, one per line,
from stdin (``ls session/*.wav | apprentice chat --speech``), or records from the microphone when
``sounddevice``, PortAudio and an input device exist. Each recording goes through
:class:`~apprentice.speech.pipeline.SpeechPipeline` (recognise, correct, snap) and the final
sentence is handed to the dialogue.

:class:`SpeechOutput` speaks the robot's sentences: on the sound device where one exists,
otherwise into numbered WAV files (``robot-001.wav``, ...) in ``$APPRENTICE_SPEECH_OUT`` (default
``./speech-out``), printing each sentence as well.
"""

from __future__ import annotations

import asyncio
import logging
import os
import sys
from collections.abc import AsyncIterator
from pathlib import Path
from typing import TextIO

import numpy as np

from apprentice.speech.asr import NOTHING_HEARD
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.tts import AudioDeviceError, Synthesiser, Voice

__all__ = ["SpeechInput", "SpeechOutput", "input_source", "microphone_available", "output_sink"]

log = logging.getLogger(__name__)

#: Environment variable naming the directory the robot's speech is written to.
OUT_ENV = "APPRENTICE_SPEECH_OUT"


def microphone_available() -> bool:
    """Whether ``sounddevice`` can open an input device here."""
    try:
        import sounddevice as sd

        sd.query_devices(kind="input")
    except Exception:  # ImportError, OSError (no PortAudio), PortAudioError (no device)
        return False
    return True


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
    microphone : bool, optional
        Record from the microphone; default: when one is available and ``paths`` is a terminal.
    """

    def __init__(self, pipeline: SpeechPipeline | None = None, paths: TextIO | None = None,
                 echo: TextIO | None = None, microphone: bool | None = None) -> None:  # fmt: skip
        self.pipeline = pipeline or SpeechPipeline()
        self.paths = paths or sys.stdin
        self.echo = echo or sys.stdout
        self.microphone = (
            microphone_available() and self.paths.isatty() if microphone is None else microphone
        )
        #: Recordings read from files are a script: the dialogue should let the robot finish
        #: before the next line (a live microphone speaks whenever the operator does).
        self.wait_for_robot = not self.microphone

    def hear(self, path: str) -> str | None:
        """The sentence understood from one recording, or None (with a message) if none."""
        try:
            result = self.pipeline.understand_file(path.strip())
        except (FileNotFoundError, ValueError) as exc:
            print(f"(cannot listen to {path.strip()!r}: {exc})", file=self.echo, flush=True)
            return None
        if not result.text:
            print(f"({NOTHING_HEARD})", file=self.echo, flush=True)
            return None
        print(f"operator (heard): {result.text}", file=self.echo, flush=True)
        return result.text

    async def lines(self) -> AsyncIterator[str]:
        """Understood sentences, one per recording, until the input ends."""
        if self.microphone:
            async for text in self._microphone():
                yield text
            return
        while True:
            line = await asyncio.to_thread(self.paths.readline)
            if not line:
                return
            if line.strip() and not line.lstrip().startswith("#"):
                text = await asyncio.to_thread(self.hear, line)
                if text:
                    yield text

    async def _microphone(self) -> AsyncIterator[str]:
        """Utterances cut from the microphone by pocketsphinx's endpointer."""
        import sounddevice as sd
        from pocketsphinx import Endpointer

        ep = Endpointer(sample_rate=16000)
        frames: list[np.ndarray] = []
        with sd.RawInputStream(samplerate=16000, channels=1, dtype="int16",
                               blocksize=ep.frame_bytes // 2) as stream:  # fmt: skip
            while True:
                buf, _ = await asyncio.to_thread(stream.read, ep.frame_bytes // 2)
                speech = ep.process(bytes(buf))
                if speech is not None:
                    frames.append(np.frombuffer(speech, dtype=np.int16))
                if frames and not ep.in_speech:
                    samples = np.concatenate(frames)
                    frames = []
                    result = await asyncio.to_thread(self.pipeline.understand, samples, 16000)
                    if result.text:
                        print(f"operator (heard): {result.text}", file=self.echo, flush=True)
                        yield result.text


class SpeechOutput:
    """Speaks the robot's sentences (see the module docstring).

    Parameters
    ----------
    synth : Synthesiser, optional
    out_dir : path, optional
        Where WAV files go when there is no sound device.
    echo : TextIO, optional
        Where the sentences are printed (default stdout).
    """

    def __init__(self, synth: Synthesiser | None = None, out_dir: str | os.PathLike | None = None,
                 echo: TextIO | None = None) -> None:  # fmt: skip
        self.synth = synth or Synthesiser(Voice("en-us", speed=160))
        self.out_dir = Path(out_dir or os.environ.get(OUT_ENV) or "speech-out")
        self.echo = echo or sys.stdout
        self.count = 0
        self._device = True

    def say(self, text: str) -> None:
        """Speak one sentence; a failing synthesiser never stops the dialogue."""
        print(f"robot: {text}", file=self.echo, flush=True)
        self.count += 1
        try:
            if self._device:
                try:
                    self.synth.play(text, blocking=False)
                    return
                except AudioDeviceError as exc:
                    log.info("%s: writing WAV files to %s instead", exc, self.out_dir)
                    self._device = False
            self.synth.to_wav(text, self.out_dir / f"robot-{self.count:03d}.wav")
        except Exception as exc:  # the dialogue must go on without a voice
            log.error("could not speak %r: %s", text, exc)


def input_source(args) -> SpeechInput:
    """The input source ``apprentice chat --speech`` uses (with ``--speaker``'s transform)."""
    return SpeechInput(SpeechPipeline(speaker=args.speaker))


def output_sink(args) -> SpeechOutput:
    """The output sink ``apprentice chat --speech`` uses."""
    return SpeechOutput()
