"""Speech recognition with pocketsphinx 5: n-best lists from files and from streams of chunks.

Three searches share one decoder (one acoustic model, one dictionary):

``"grammar"``
    the JSGF grammar of commands generated from the NLU templates: precise while the dialogue
    expects a command or an answer the grammar covers;
``"lm"``
    the domain trigram model generated from the NLU corpus: freer word order, for open turns;
``"general"``
    pocketsphinx's general US English model (27 MB, loaded only when asked for), as a baseline.

Audio passes the front end of :mod:`apprentice.speech.audio` first (16 kHz mono, silence and
clipping checks, a -60 dBFS dither).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apprentice.speech import audio
from apprentice.speech.domain import DomainModels

log = logging.getLogger(__name__)

SEARCHES = ("grammar", "lm", "both", "general")
#: Suffix naming a search decoded with the speaker's enrolment transform (``"grammar+mllr"``)
#: in data sets and corrector files.
ENROLLED = "+mllr"
NOTHING_HEARD = "I did not hear anything"

#: Decoder settings that differ from pocketsphinx's defaults (beam 1e-48, wbeam 7e-29, pbeam
#: 1e-48, wip 0.65): wider beams keep the spoken sentence in the lattice (pocketsphinx's defaults
#: prune it out of the n-best list of one command in twelve) and a lower word insertion penalty
#: favours the short commands. Chosen on a development set of the *training* voices, measured by
#: ``benchmarks/bench_decoder.py`` (figures in docs/speech.md).
DECODER_SETTINGS = {"beam": 1e-60, "wbeam": 1e-40, "pbeam": 1e-60, "wip": 0.2}


@dataclass(frozen=True)
class Hypothesis:
    """One entry of an n-best list.

    Attributes
    ----------
    text : str
        The recognised words, lower case, single spaces.
    score : float
        Path score (natural log, acoustic plus language model); higher is better.
    """

    text: str
    score: float


@dataclass(frozen=True)
class Recognition:
    """The result of recognising one utterance.

    Attributes
    ----------
    nbest : tuple of Hypothesis
        Distinct hypotheses, best first (empty when nothing was heard).
    search : str
        Which search produced them.
    levels : audio.LevelReport
        What the front end measured.
    decode_s : float
        Wall-clock seconds spent decoding.
    decode_cpu_s : float
        CPU seconds of this process spent decoding (the machine may be shared).
    message : str
        ``""``, or what went wrong in words (``"I did not hear anything"``, clipping).
    """

    nbest: tuple[Hypothesis, ...]
    search: str
    levels: audio.LevelReport
    decode_s: float
    decode_cpu_s: float
    message: str = ""

    @property
    def text(self) -> str:
        """The 1-best hypothesis, or ``""``."""
        return self.nbest[0].text if self.nbest else ""

    @property
    def heard(self) -> bool:
        """True when there is at least one hypothesis."""
        return bool(self.nbest)

    @property
    def real_time_factor(self) -> float:
        """Decoding time divided by audio duration."""
        return self.decode_s / self.levels.duration_s if self.levels.duration_s else 0.0

    def to_dict(self) -> dict:
        """A JSON-ready dictionary."""
        return {
            "nbest": [{"text": h.text, "score": round(h.score, 3)} for h in self.nbest],
            "search": self.search,
            "duration_s": round(self.levels.duration_s, 3),
            "rms_dbfs": round(self.levels.rms_dbfs, 1) if self.levels.duration_s else None,
            "clipped": self.levels.clipped,
            "real_time_factor": round(self.real_time_factor, 4),
            "message": self.message,
        }


@dataclass
class Recogniser:
    """pocketsphinx with the domain's grammar and language model.

    Parameters
    ----------
    models : DomainModels, optional
        Grammar, language model and dictionary; :meth:`DomainModels.default` when omitted.
    search : str
        Default search, one of :data:`SEARCHES`.
    n_best : int
        Length of the n-best list.
    dither_dbfs : float or None
        RMS level of the front end's dither; ``None`` switches it off (for measuring).
    strict : bool
        Refuse audio that is not 16 kHz mono instead of converting it.
    seed : int
        Seed of the dither noise (recognition is then reproducible).
    decoder_settings : dict
        pocketsphinx options (:data:`DECODER_SETTINGS` by default; ``{}`` for its own defaults).
    grammar_first : bool
        Put the sentences the command grammar accepts before the partial paths in the n-best
        list of a grammar search (see :meth:`_nbest`).
    mllr : path, optional
        The operator's speaker transform (:func:`apprentice.speech.enrol.enrol`), applied to
        the acoustic model's means.
    """

    models: DomainModels | None = None
    search: str = "grammar"
    n_best: int = 10
    dither_dbfs: float | None = -60.0
    strict: bool = False
    seed: int = 0
    decoder_settings: dict = field(default_factory=lambda: dict(DECODER_SETTINGS))
    grammar_first: bool = True
    mllr: str | os.PathLike | None = None
    _decoder: Any = field(default=None, init=False, repr=False)  # a pocketsphinx Decoder
    _searches: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        self._check_search(self.search)
        if not isinstance(self.n_best, int) or self.n_best < 1:
            raise ValueError(f"n_best must be a positive int, got {self.n_best!r}")
        if self.mllr is not None and not os.path.isfile(self.mllr):
            raise FileNotFoundError(
                f"speaker transform {self.mllr} not found: make one with 'apprentice enrol'"
            )
        self._rng = np.random.default_rng(self.seed)

    @staticmethod
    def _check_search(search: str) -> None:
        if search not in SEARCHES:
            raise ValueError(f"search must be one of {SEARCHES}, got {search!r}")

    def _activate(self, search: str):
        """The decoder with ``search`` active (loading the decoder and the search on first use)."""
        from pocketsphinx import Decoder, get_model_path

        if self.models is None:
            self.models = DomainModels.default()
        if self._decoder is None:
            hmm = get_model_path("en-us/en-us")
            if not os.path.isdir(hmm):
                raise FileNotFoundError(
                    f"pocketsphinx acoustic model missing at {hmm}: pip install pocketsphinx==5.1.1"
                )
            t0 = time.perf_counter()
            # pocketsphinx 5 cannot start without a search (lm=None crashes), so the decoder starts
            # with its general model (memory-mapped, cheap) as the "general" search.
            speaker = {"mllr": str(self.mllr)} if self.mllr is not None else {}
            self._decoder = Decoder(hmm=hmm, samprate=audio.TARGET_RATE, loglevel="FATAL",
                                    **self.decoder_settings, **speaker)  # fmt: skip
            for word, phones in self.models.extra_words().items():
                self._decoder.add_word(word, phones, False)
            self._searches = {"general": self._decoder.current_search()}
            log.debug("pocketsphinx loaded in %.2f s", time.perf_counter() - t0)
        if search not in self._searches:
            if search == "both":
                raise ValueError("activate 'grammar' and 'lm' one at a time")
            if search == "grammar":
                self._decoder.add_jsgf_file(search, str(self.models.jsgf))
            else:
                self._decoder.add_lm_file(search, str(self.models.arpa))
            self._searches[search] = search
        self._decoder.activate_search(self._searches[search])
        return self._decoder

    def recognise(self, samples: np.ndarray, rate: int, search: str | None = None) -> Recognition:
        """Recognise one utterance.

        Parameters
        ----------
        samples : ndarray, shape (n_samples,) or (n_samples, n_channels)
            Float samples in [-1, 1] or int16.
        rate : int
            Sample rate in Hz (converted to 16 kHz unless ``strict``).
        search : str, optional
            Overrides :attr:`search`.

        Returns
        -------
        Recognition
        """
        mono = audio.to_mono_16k(samples, rate, strict=self.strict)
        search = search or self.search
        self._check_search(search)
        stream = Stream(self, search, live=False)
        stream.feed(mono)
        return stream.finish()

    def recognise_file(self, path: str | os.PathLike, search: str | None = None) -> Recognition:
        """Recognise a WAV (or any libsndfile-readable) file."""
        samples, rate = audio.read_wav(path)
        return self.recognise(samples, rate, search)

    def stream(self, search: str | None = None) -> Stream:
        """Start decoding an utterance that arrives in chunks of 16 kHz mono audio."""
        search = search or self.search
        self._check_search(search)
        return Stream(self, search, live=True)

    def _nbest(self, decoder, search: str) -> tuple[Hypothesis, ...]:
        """Distinct hypotheses, best first (pocketsphinx repeats a string for each alignment).

        pocketsphinx's n-best list of a grammar search also holds paths that stop inside the
        grammar ("do" for "do it again"); with :attr:`grammar_first` the sentences the grammar
        accepts come first, in their order, and the partial ones after them.
        """
        best: dict[str, float] = {}
        for k, hyp in enumerate(decoder.nbest()):
            if len(best) >= self.n_best or k >= 20 * self.n_best:
                break
            if hyp is None:
                continue
            text = " ".join(w for w in hyp.hypstr.split() if not w.startswith(("<", "[", "++")))
            if text and text not in best:
                best[text] = math.log(hyp.score) if hyp.score > 0 else -math.inf
        top = decoder.hyp()
        if top is not None and top.hypstr and top.hypstr not in best:
            best = {top.hypstr: math.log(top.score) if top.score > 0 else -math.inf, **best}
        hypotheses = [Hypothesis(t, s) for t, s in best.items()][: self.n_best]
        if search == "grammar" and self.grammar_first and self.models is not None:
            accepted = self.models.accepted  # (_activate has loaded them)
            hypotheses.sort(key=lambda h: h.text not in accepted)  # stable: keeps the order
        return tuple(hypotheses)


def merge_nbest(*lists: Sequence[Hypothesis], n: int = 10) -> tuple[Hypothesis, ...]:
    """Interleave n-best lists (first entries first), dropping repeated texts; at most ``n``."""
    out: dict[str, Hypothesis] = {}
    for k in range(max((len(x) for x in lists), default=0)):
        for x in lists:
            if k < len(x) and x[k].text not in out:
                out[x[k].text] = x[k]
    return tuple(out.values())[:n]


class Stream:
    """One utterance being decoded chunk by chunk (see :meth:`Recogniser.stream`).

    Chunks must already be 16 kHz mono (a microphone opened at that rate); a stream cannot resample
    without clicks at chunk edges, so other rates are refused when the recording is opened.

    A *live* stream decodes each chunk as it arrives, with pocketsphinx's running cepstral mean,
    which starts from a generic estimate and adapts over the first utterances of a session. A
    stream that is not live (:meth:`Recogniser.recognise`) decodes the whole utterance at
    :meth:`finish`, starting from the same cepstral-mean prior every time, so that a recording's
    result does not depend on the ones before it. Measured on a fresh decoder, "glue the head" by
    ``en-us+f2`` came out as nothing chunk by chunk and right as a whole.
    """

    def __init__(self, recogniser: Recogniser, search: str, live: bool) -> None:
        self._rec = recogniser
        self._search = search
        self._live = live
        self._first_search = "grammar" if search == "both" else search
        self._decoder = recogniser._activate(self._first_search)
        self._chunks: list[np.ndarray] = []
        self._pcm: list[bytes] = []
        # a recording starts from the same cepstral-mean prior and dither noise every time, so
        # that its result does not depend on what was decoded before
        self._rng = recogniser._rng if live else np.random.default_rng(recogniser.seed)
        if not live:
            self._decoder.reinit_feat()  # resets the running cepstral mean
        self._decode_s = 0.0
        self._decode_cpu_s = 0.0
        self._decoder.start_utt()
        self._open = True

    def feed(self, chunk: np.ndarray) -> None:
        """Decode one chunk, shape (n,): float in [-1, 1] or int16, 16 kHz mono."""
        if not self._open:
            raise RuntimeError("this stream is finished; start a new one with Recogniser.stream()")
        x = np.asarray(chunk)
        if x.ndim != 1:
            raise ValueError(f"a stream chunk must be mono, shape (n,), got shape {x.shape}")
        x = x.astype(np.float32) / 32768.0 if x.dtype == np.int16 else x.astype(np.float32)
        self._chunks.append(x)
        t0, c0 = time.perf_counter(), time.process_time()
        pcm = audio.to_pcm16(audio.dither(x, self._rec.dither_dbfs, self._rng))
        if self._live:
            self._decoder.process_raw(pcm, False, False)
        self._pcm.append(pcm)
        self._decode_s += time.perf_counter() - t0
        self._decode_cpu_s += time.process_time() - c0

    def finish(self) -> Recognition:
        """End the utterance and return its n-best list."""
        if not self._open:
            raise RuntimeError("this stream is already finished")
        t0, c0 = time.perf_counter(), time.process_time()
        levels = audio.levels(np.concatenate(self._chunks) if self._chunks else np.zeros(0))
        if not self._live and not levels.silent:
            self._decoder.process_raw(b"".join(self._pcm), False, True)
        self._decoder.end_utt()
        self._open = False
        nbest: tuple[Hypothesis, ...] = ()
        if not levels.silent:
            nbest = self._rec._nbest(self._decoder, self._first_search)
            if self._search == "both":
                decoder = self._rec._activate("lm")
                decoder.start_utt()
                decoder.process_raw(b"".join(self._pcm), False, True)
                decoder.end_utt()
                nbest = merge_nbest(nbest, self._rec._nbest(decoder, "lm"), n=self._rec.n_best)
        self._decode_s += time.perf_counter() - t0
        self._decode_cpu_s += time.process_time() - c0
        message = ""
        if not nbest:
            message = NOTHING_HEARD
        elif levels.clipped:
            pct = 100 * levels.clipped_fraction
            message = f"the recording is clipped ({pct:.1f} % of the samples at full scale)"
            log.warning("%s; recognition may suffer", message)
        return Recognition(nbest, self._search, levels, self._decode_s, self._decode_cpu_s, message)
