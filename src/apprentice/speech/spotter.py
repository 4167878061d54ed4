"""A keyword spotter for stop orders that runs on the microphone's stream all the time.

The full recogniser (Whisper, or pocketsphinx's grammar search) decodes an utterance once the
end-pointer has closed it, which took 1.2-1.8 s for a spoken "stop" on this machine
(``benchmarks/bench_stop_latency.py``). :class:`StopSpotter` runs beside it on every 32 ms frame:

* pocketsphinx's keyphrase search (``kws``) listens for the stop words (:data:`STOP_WORDS`) and,
  in a second decoder, for the stop phrases (:data:`STOP_PHRASES`; a keyphrase search that also
  holds "stop" fires on the first word and never finishes "stop the robot"), each with its own
  detection threshold (:data:`THRESHOLDS`);
* Silero VAD (:class:`apprentice.speech.vad.SileroEndpointer`, the hangover of the
  microphone's) cuts the stream into stretches of speech;
* when a stretch closes, it is a stop order if the keyphrases found in it *cover* it: every part
  of the speech lies within ``tolerance_s`` of a detection, and none of it before the first
  (``lead_s``: the VAD starts a stretch late, so a stop order's keyphrase begins before it).
  "stop", "halt", "emergency stop", "stop stop stop" and "stop the robot" are covered; "stop
  teaching", "start teaching mode" (a "stop" is often found in "start"), "that is all" ("halt"
  found in "is all") or "yes please do that" ("freeze stop") are not, because speech goes on
  outside the keyphrases.

So the stop comes one hangover (0.2 s) after the end of the speech, whatever the recogniser is
busy with. A stretch is taken as a whole: a stop word followed by more speech after a pause
shorter than the hangover is not a stop order (the full recogniser still hears it).

The thresholds were chosen on espeak-ng's *training* voices (``bench_stop_latency.py --voices
train``); the false-alarm and miss rates on held-apart voices are in docs/speech.md.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import numpy as np

from apprentice.speech import audio
from apprentice.speech.vad import FRAME, SileroEndpointer

__all__ = ["STOP_PHRASES", "STOP_WORDS", "THRESHOLDS", "Spotted", "StopSpotter", "covered"]

#: One-word stop orders of the NLU's stop rule, spotted by one keyphrase search.
STOP_WORDS = ("stop", "halt", "freeze", "abort", "emergency")
#: Stop orders of several words, spotted by a second keyphrase search.
STOP_PHRASES = ("stop the robot", "stop the arm", "emergency stop")
#: Detection threshold of each keyphrase (pocketsphinx's ``kws_threshold``, the ratio of the
#: keyphrase's likelihood to the phone loop's that it must exceed: lower finds more, and more
#: falsely). Chosen on espeak-ng's training voices: "halt" was found in "that is all", "hello"
#: and "no" at 1e-10 and "stop" missed by some voices at 1e-20; once no speech may come before
#: the first keyphrase (session 9), "stop", "emergency" and the phrases were lowered 1e5-fold
#: (every third training sentence: 36 -> 39 of 64 stop orders taken, 2 -> 4 false stops of 768).
THRESHOLDS: dict[str, float] = {
    "stop": 1e-30,
    "halt": 1e-5,
    "freeze": 1e-20,
    "abort": 1e-20,
    "emergency": 1e-25,
    "stop the robot": 1e-40,
    "stop the arm": 1e-40,
    "emergency stop": 1e-45,
}
#: pocketsphinx decodes at 100 frames per second.
FRAMES_PER_S = 100.0


@dataclass(frozen=True)
class Spotted:
    """A stop order heard by the spotter.

    Attributes
    ----------
    words : tuple of str
        The keyphrases found, in order.
    start_s, end_s : float
        Where the stretch of speech started and where the VAD closed it, in seconds of audio
        since the spotter started.
    """

    words: tuple[str, ...]
    start_s: float
    end_s: float

    @property
    def text(self) -> str:
        """The stop order as a sentence for the NLU (``"stop"``, ``"stop the robot"``)."""
        return " ".join(self.words)


def covered(
    detections: list[tuple[float, float]], start: float, end: float, tolerance: float,
    lead: float | None = None,
) -> bool:  # fmt: skip
    """Whether the intervals ``detections`` cover ``[start, end]`` with gaps of at most
    ``tolerance`` (between them and at the end) and at most ``lead`` before the first.

    Parameters
    ----------
    detections : list of (float, float)
        Keyphrase intervals (start, end), in seconds.
    start, end : float
        The stretch of speech.
    tolerance : float
        Seconds of speech that may lie outside every detection, at each gap and at the end.
    lead : float, optional
        Seconds of speech that may lie before the first detection (default ``tolerance``).
    """
    lead = tolerance if lead is None else lead
    reach, slack = start, lead  # speech up to ``reach`` is accounted for
    for a, b in sorted(detections):
        if a > reach + slack:
            return False
        if b > reach:
            reach, slack = b, tolerance
    return reach > start and reach >= end - tolerance


class _Keyphrases:
    """One pocketsphinx keyphrase search over a continuous stream (restarted by :meth:`restart`
    so that its detection list stays short)."""

    def __init__(self, phrases: tuple[str, ...], thresholds: dict[str, float]) -> None:
        from pocketsphinx import Decoder, get_model_path

        with tempfile.TemporaryDirectory() as tmp:
            keyfile = os.path.join(tmp, "keyphrases.txt")
            with open(keyfile, "w", encoding="utf-8") as f:
                f.writelines(f"{p} /{thresholds[p]:g}/\n" for p in phrases)
            self._decoder = Decoder(hmm=get_model_path("en-us/en-us"), kws=keyfile,
                                    samprate=audio.TARGET_RATE, loglevel="FATAL")  # fmt: skip
        #: Seconds of audio before the current pocketsphinx utterance.
        self.offset = 0.0
        self._decoder.start_utt()

    def process(self, pcm: bytes) -> list[tuple[str, float, float]]:
        """Decode one frame; every keyphrase found in the current utterance so far, (phrase,
        start s, end s). pocketsphinx moves a detection's end on, in place, while the
        keyphrase's score still grows: a "stop" is first reported when its final state
        passes the threshold, often in the vowel, and ends with the "p" some frames later."""
        self._decoder.process_raw(pcm, False, False)
        if self._decoder.hyp() is None:
            return []
        return [(s.word.strip(), self.offset + s.start_frame / FRAMES_PER_S,
                 self.offset + s.end_frame / FRAMES_PER_S)
                for s in self._decoder.seg()]  # fmt: skip

    def restart(self, now: float) -> None:
        """Start a new utterance at ``now`` (seconds of audio since the spotter started)."""
        self._decoder.end_utt()
        self._decoder.start_utt()
        self.offset = now


class StopSpotter:
    """Hears stop orders in a continuous 16 kHz stream, frame by frame (see the module
    docstring).

    Parameters
    ----------
    thresholds : dict, optional
        Keyphrase -> pocketsphinx detection threshold (default :data:`THRESHOLDS`).
    hangover_s : float
        Seconds of non-speech that close a stretch of speech (the spotter's latency).
    tolerance_s : float
        Seconds of a stretch that may lie outside the keyphrases found, between them and at
        the end.
    lead_s : float
        Seconds of a stretch that may lie before the first keyphrase found. The VAD starts a
        stretch late (two frames above its threshold), so a stop order's keyphrase begins
        before it (by 0.02-0.6 s on the 16 training voices); in "that is all" ("halt"), "good
        morning" ("abort") or "yes please do that" ("freeze stop") a word of its own comes
        first (0.05-0.2 s of speech before the first keyphrase).
    grace_s : float
        Seconds after the VAD's close during which a late keyphrase may still cover it.
    dither_dbfs : float
        Level of the dither added before the keyphrase search (digital silence upsets it).
    seed : int
        Seed of the dither.
    """

    #: Samples per frame (16 kHz, int16).
    frame = FRAME

    def __init__(self, thresholds: dict[str, float] | None = None, hangover_s: float = 0.2,
                 tolerance_s: float = 0.25, lead_s: float = 0.0, grace_s: float = 0.1,
                 dither_dbfs: float = -60.0, seed: int = 0) -> None:  # fmt: skip
        self.thresholds = dict(THRESHOLDS if thresholds is None else thresholds)
        missing = [p for p in (*STOP_WORDS, *STOP_PHRASES) if p not in self.thresholds]
        if missing:
            raise ValueError(f"thresholds has no value for {missing}")
        self.hangover_s = hangover_s
        self.tolerance_s = tolerance_s
        self.lead_s = lead_s
        self.grace_s = grace_s
        self.dither_dbfs = dither_dbfs
        self._rng = np.random.default_rng(seed)
        self._searches = [_Keyphrases(STOP_WORDS, self.thresholds),
                          _Keyphrases(STOP_PHRASES, self.thresholds)]  # fmt: skip
        self._vad = SileroEndpointer(hangover_s=hangover_s, pre_roll_s=0.0)
        self._found: list[tuple[str, float, float]] = []  # of the searches' current utterances
        self._since = 0.0  # detections ending before this are of an earlier stretch
        self._pending: tuple[float, float] | None = None  # a closed stretch being judged
        self._now = 0.0

    @property
    def now(self) -> float:
        """Seconds of audio processed."""
        return self._now

    def process(self, frame: np.ndarray) -> Spotted | None:
        """One frame in (int16 or float in [-1, 1], shape (512,)); a :class:`Spotted` when a
        stretch of speech that is a stop order has just closed, else None.

        A stretch is judged when the VAD closes it and again on each frame for ``grace_s``
        after (pocketsphinx reports a keyphrase up to 0.2 s after its end: "abort", "halt").
        """
        x = np.asarray(frame)
        if x.shape != (FRAME,):
            raise ValueError(f"a spotter frame has shape ({FRAME},), got {x.shape}")
        x = x.astype(np.float32) / 32768.0 if x.dtype == np.int16 else x.astype(np.float32)
        dithered = audio.to_pcm16(audio.dither(x, self.dither_dbfs, self._rng))
        self._found = [d for search in self._searches for d in search.process(dithered)]
        was_in_speech = self._vad.in_speech
        self._vad.process(audio.to_pcm16(x))
        self._now += FRAME / audio.TARGET_RATE
        if self._vad.in_speech and not was_in_speech:  # a new stretch: forget the last one
            self._pending, self._since = None, self._vad.speech_start - 1.0
        if was_in_speech and not self._vad.in_speech:
            self._pending = (self._vad.speech_start, self._vad.speech_end - self.hangover_s)
        if self._pending is None:
            if not self._vad.in_speech and self._now - self._searches[0].offset > 10.0:
                self._restart()  # a long silence: keep the detection lists short
            return None
        start, end = self._pending
        inside = [d for d in self._found if d[2] > max(start - self.tolerance_s, self._since)]
        if covered([(a, b) for _, a, b in inside], start, end, self.tolerance_s, self.lead_s):
            self._restart()
            return Spotted(_outermost(inside), start, self._now)
        if self._now > end + self.hangover_s + self.grace_s:
            self._restart()
        return None

    def _restart(self) -> None:
        for search in self._searches:
            search.restart(self._now)
        self._found, self._pending = [], None


def _outermost(found: list[tuple[str, float, float]]) -> tuple[str, ...]:
    """The keyphrases of ``found`` (phrase, start, end) that lie in no longer one (by more than
    half their length: "stop" found again in the end of "stop the robot"), in order."""

    def inside(a: float, b: float, a2: float, b2: float) -> bool:
        return b2 - a2 > b - a and min(b, b2) - max(a, a2) > 0.5 * (b - a)

    return tuple(
        w
        for w, a, b in sorted(found, key=lambda d: d[1])
        if not any(inside(a, b, a2, b2) for _, a2, b2 in found)
    )
