"""Speech at the station: the browser's microphone in, the robot's voice out.

* :class:`BrowserSpeech.hear` takes a WAV recorded by the page (push-to-talk), has the system's
  recogniser understand it (:class:`apprentice.speech.pipeline.SpeechPipeline`: recognition,
  correction, snapping) and publishes the sentence as the operator's utterance -- the same path
  as a typed line, so the dialogue confirms what it is not sure of as it always does.
* :class:`BrowserSpeech` also synthesises every prompt of the robot (espeak-ng,
  :class:`apprentice.speech.tts.Synthesiser`) in a worker thread and publishes a
  :class:`~.messages.Voice` on ``station/voice`` whose URL serves the WAV, so the page can play
  it (or not: the page has a mute switch).
"""

from __future__ import annotations

import io
import itertools
from collections import OrderedDict
from typing import Any

import numpy as np
import soundfile as sf

from apprentice.bus import Bus, Unit
from apprentice.messages import Prompt, Utterance, topics
from apprentice.station.messages import VOICE, Voice

__all__ = ["BrowserSpeech", "SpeechInputError"]

#: Longest recording accepted from the page, s.
MAX_RECORDING_S = 30.0
#: How many synthesised sentences are kept for the page to fetch.
KEEP_VOICES = 32


class SpeechInputError(ValueError):
    """A recording that cannot be understood as audio (the message says why)."""


class BrowserSpeech(Unit):
    """Recognition of the page's recordings and synthesis of the robot's prompts.

    Parameters
    ----------
    bus : Bus
    pipeline : SpeechPipeline, optional
        Made on first use (loading the recogniser takes a second or two).
    synthesiser : Synthesiser, optional
    voice : bool
        Synthesise the prompts (off: the page shows text only).
    refusal : str, optional
        Why recordings cannot be understood (no recogniser of the operator's language): every
        recording is then refused with it, before any recognition, and the page says it at the
        push-to-talk button.
    """

    def __init__(
        self,
        bus: Bus,
        pipeline: Any = None,
        synthesiser: Any = None,
        voice: bool = True,
        name: str = "speech",
        refusal: str | None = None,
    ) -> None:
        super().__init__(bus, name=name)
        self.refusal = refusal
        self._pipeline = pipeline
        self._synthesiser = synthesiser
        self.voice = voice
        self._wavs: OrderedDict[str, bytes] = OrderedDict()
        from apprentice.speech.whisper import BEAM_SIZE

        self._beam = BEAM_SIZE
        self._ids = itertools.count(1)
        self.heard = 0

    @property
    def pipeline(self):
        if self._pipeline is None:
            from apprentice.speech.pipeline import SpeechPipeline

            self._pipeline = SpeechPipeline()
        return self._pipeline

    @property
    def beam(self) -> int:
        """The recogniser's beam width (Whisper's ``beam_size``: also how many hypotheses it
        gives the corrector); a new width applies from the next recording on."""
        return self._beam

    @beam.setter
    def beam(self, width: int) -> None:
        if self.pipeline.search != "whisper":  # pocketsphinx's beams are fixed when it is made
            raise ValueError(f"the {self.pipeline.search} recogniser's beam is not live")
        self._beam = int(width)

    def _understand(self, samples: np.ndarray, rate: int) -> Any:
        recogniser = self.pipeline.recogniser
        if getattr(recogniser, "beam_size", self._beam) != self._beam:
            recogniser.beam_size = self._beam
            self.log.info("recogniser beam set to %d", self._beam)
        return self.pipeline.understand(samples, rate)

    async def on_start(self) -> None:
        self.subscribe(topics.PROMPT, self._on_prompt)

    # -- in
    async def hear(self, wav: bytes) -> dict:
        """Understand one recording and publish what was said.

        Returns
        -------
        dict
            ``{"text": ..., "frame": ..., "nbest": [...]}``; ``text`` is "" when nothing was heard
            (then nothing is published).

        Raises
        ------
        SpeechInputError
            If ``wav`` is not a sound file, or is empty or too long, or with :attr:`refusal`.
        """
        if self.refusal:
            raise SpeechInputError(self.refusal)
        samples, rate = read_recording(wav)
        understanding = await self.to_thread(self._understand, samples, rate)
        text = understanding.text
        self.heard += 1
        if text:
            self.log.info("heard %r", text)
            self.bus.publish(topics.UTTERANCE, Utterance(text=text, source="asr"))
        else:
            self.log.info("heard nothing in a %.1f s recording", len(samples) / rate)
        nbest = [h.text for h in understanding.recognition.nbest]
        return {"text": text, "frame": understanding.frame, "nbest": nbest[:5]}

    # -- out
    async def _on_prompt(self, prompt: Prompt) -> None:
        if not self.voice:
            return
        try:
            wav = await self.to_thread(self._synthesise, prompt.text)
        except Exception as exc:  # no voice is no reason to stop the dialogue
            self.log.warning("cannot synthesise %r: %s", prompt.text, exc)
            return
        key = f"{next(self._ids)}"
        self._wavs[key] = wav
        while len(self._wavs) > KEEP_VOICES:
            self._wavs.popitem(last=False)
        self.bus.publish(VOICE, Voice(text=prompt.text, url=f"/voice/{key}.wav"))

    def _synthesise(self, text: str) -> bytes:
        if self._synthesiser is None:
            from apprentice.speech.tts import Synthesiser

            self._synthesiser = Synthesiser()
        samples, rate = self._synthesiser.synthesise(text)
        buffer = io.BytesIO()
        sf.write(buffer, samples, rate, subtype="PCM_16", format="WAV")
        return buffer.getvalue()

    def wav(self, key: str) -> bytes | None:
        """The WAV of a synthesised sentence, if it is still kept."""
        return self._wavs.get(key)


def read_recording(wav: bytes) -> tuple[np.ndarray, int]:
    """Samples (mono float32) and rate of a recording posted by the page.

    Raises
    ------
    SpeechInputError
    """
    if not wav:
        raise SpeechInputError("the recording is empty")
    try:
        samples, rate = sf.read(io.BytesIO(wav), dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError, TypeError) as exc:
        raise SpeechInputError(f"the recording is not a sound file: {exc}") from None
    if len(samples) == 0:
        raise SpeechInputError("the recording holds no sample")
    if len(samples) / rate > MAX_RECORDING_S:
        raise SpeechInputError(
            f"the recording lasts {len(samples) / rate:.0f} s; at most {MAX_RECORDING_S:.0f} s"
        )
    return samples.mean(axis=1), int(rate)
