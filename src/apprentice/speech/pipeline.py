"""Speech understanding end to end: recognise -> correct -> snap -> NLU frame.

This is the chain of the design brief's diagram (ASR n-best -> ASR correction -> NLU), used by
``apprentice listen``, ``apprentice chat --speech`` and the benchmark.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import jellyfish
import numpy as np
from rapidfuzz.distance import Levenshtein

from apprentice.speech import audio
from apprentice.speech.agreement import AgreementRule, Parse, Reading, agree, confirms, frame_key
from apprentice.speech.asr import ENROLLED, Recogniser, Recognition
from apprentice.speech.correction import Corrector
from apprentice.speech.coverage import content_coverage, template_words
from apprentice.speech.domain import DATA_DIR, DomainModels
from apprentice.speech.snap import Snapper
from apprentice.speech.whisper import SECOND_OPINION

log = logging.getLogger(__name__)

#: The search the pipeline uses unless told otherwise (the benchmark says why): Whisper
#: tiny.en (:mod:`apprentice.speech.whisper`); ``"grammar"``, ``"lm"`` and ``"both"`` are
#: pocketsphinx's searches (:mod:`apprentice.speech.asr`).
DEFAULT_SEARCH = "whisper"
#: What the robot says when it is not sure what it heard.
NOT_CAUGHT = "Sorry, I did not catch that"
#: Least posterior probability of the chosen frame over a pocketsphinx n-best list for the
#: pipeline to act on it (see :meth:`SpeechPipeline.confidence`; its scores are no
#: log-probabilities, so this asks whether the corrector kept the 1-best's frame).
MIN_CONFIDENCE = 0.7
#: Whisper's decision (:mod:`apprentice.speech.agreement`): act on the frame at least 70 % of
#: the n-best mass agrees on. Chosen on the development data (the espeak-ng training voices
#: cross-validated by voice, and the espeak-ng test and Flite voices of ``speech-bench --seed
#: 2``) by ``benchmarks/bench_agreement.py``: the most intent+slot accuracy minus five times the
#: confident wrong commands, summed over the three (docs/speech.md, "session 8"). Round 2
#: added the loose readings (content coverage >= 0.8, a span of two tokens or more), chosen
#: with the development paraphrases (``data/speech/dev_paraphrases.tsv``) as the most utility
#: with no development set's confident wrong commands above the strict rule's (docs/speech.md,
#: "Loose phrasings"). A loose reading of a command that moves the arm needs the same 0.7 as
#: the sweep chose: 0.9 refused "glue the outline at twenty millimetres per second in
#: continuous mode" heard right at 0.72, and a spoken execution is proposed before it moves.
WHISPER_RULE = AgreementRule(
    min_agreement=0.7, min_word_logprob=-1.5, min_coverage=0.6, corrected_weight=1.0,
    max_change=0.5, min_content_coverage=0.8, loose_moving_agreement=0.7, min_loose_span=2,
)  # fmt: skip

#: A second opinion's n-best list, made only when asked: ``() -> (texts, scores)``.
SecondOpinion = Callable[[], tuple[list[str], list[float]]]

#: How many of the best hypotheses are searched for a stop order (see ``SpeechPipeline``).
STOP_WINDOW = 3
#: Words a bare stop order is made of ("stop", "stop the robot now", "halt").
STOP_WORDS = frozenset(
    {
        "stop",
        "halt",
        "emergency",
        "the",
        "robot",
        "arm",
        "now",
        "please",
        "everything",
        "it",
        "immediately",
    }
)


def corrector_path(search: str, directory: Path = DATA_DIR) -> Path:
    """Where the trained corrector for ``search`` lives."""
    return Path(directory) / f"corrector-{search}.json"


def load_corrector(search: str) -> Corrector:
    """The trained corrector for ``search``, or a FileNotFoundError naming the command to run."""
    path = corrector_path(search)
    if not path.exists():
        raise FileNotFoundError(
            f"no trained corrector at {path}: run 'python -m apprentice.speech.train' "
            "(see data/speech/README.md)"
        )
    return Corrector.load(path)


@dataclass(frozen=True)
class Understanding:
    """Everything the pipeline found out about one utterance.

    Attributes
    ----------
    recognition : Recognition
        The recogniser's n-best list and levels.
    corrected : str
        The corrector's sentence ("" if nothing was heard); for Whisper, the reading the
        decision chose (a hypothesis as heard, or its correction).
    text : str
        The final sentence, after snapping.
    snapped : bool
        Whether snapping changed the corrected sentence.
    frame : dict or None
        The NLU frame (``{"intent": ..., "slots": ...}``), None if nothing was heard.
    confidence : float
        For Whisper, the agreement of the n-best list on the frame (the posterior mass of the
        hypotheses whose reading gives it, :func:`apprentice.speech.agreement.agree`); for
        pocketsphinx, the frame's posterior (:meth:`SpeechPipeline.confidence`); 0 when
        nothing was heard.
    refused : bool
        The pipeline was not confident enough to act: ``text`` is ``""`` and the robot should
        say :data:`NOT_CAUGHT`.
    second_opinion : Recognition or None
        The second Whisper model's recognition of the utterance, when it was asked
        (:data:`~apprentice.speech.whisper.SECOND_OPINION`); ``confidence`` is then its
        agreement if it confirmed the frame.
    """

    recognition: Recognition
    corrected: str
    text: str
    snapped: bool
    frame: dict | None
    confidence: float = 0.0
    refused: bool = False
    second_opinion: Recognition | None = None

    def to_dict(self) -> dict:
        """A JSON-ready dictionary (what ``apprentice listen`` prints)."""
        return {
            **self.recognition.to_dict(),
            "corrected": self.corrected,
            "text": self.text,
            "snapped": self.snapped,
            "frame": self.frame,
            "confidence": round(self.confidence, 3),
            "refused": self.refused,
            "second_opinion": self.second_opinion and self.second_opinion.to_dict()["nbest"],
        }


@dataclass
class SpeechPipeline:
    """Recogniser, corrector, snapper and NLU, loaded on first use.

    Parameters
    ----------
    search : str
        Recogniser: ``"whisper"`` (the default), or pocketsphinx's ``"grammar"``, ``"lm"`` or
        ``"both"``; its own corrector is used.
    correct : bool
        Run the statistical corrector (otherwise the 1-best goes on).
    snap : bool
        Snap onto the nearest domain sentence when the NLU grammar does not accept the sentence.
    strict : bool
        Refuse audio that is not 16 kHz mono instead of converting it.
    safe_stop : bool
        Safety first: when one of the :data:`STOP_WINDOW` best hypotheses is a bare stop
        order (only :data:`STOP_WORDS`, such as "stop" or "halt the robot") and the sentence
        the corrector chose is not a stop, the stop order wins. A needless stop costs a
        restart; a missed one can hurt ("stop" is confused with "slow" by the recogniser).
    models : DomainModels, optional
        Defaults to :meth:`DomainModels.default`.
    speaker : path, optional
        The operator's speaker transform from ``apprentice enrol``.
    corrector : str, optional
        Which trained corrector (``data/speech/corrector-NAME.json``): by default the search's
        own, and for the grammar search with a speaker transform the one trained on enrolled
        voices (``"grammar+mllr"``).
    refuse : bool
        Honest refusal: give no sentence (``Understanding.refused``) when the pipeline is not
        sure: for Whisper, when the n-best list does not agree on a complete frame
        (``agreement``); for pocketsphinx, when the frame's confidence is under
        ``min_confidence`` or the NLU rules do not accept the sentence.
    min_confidence : float
        See :data:`MIN_CONFIDENCE` (pocketsphinx).
    agreement : AgreementRule
        Whisper's decision, :data:`WHISPER_RULE` (:mod:`apprentice.speech.agreement`).
    refuse_unknown : bool
        Also refuse a sentence with a word the domain does not know (:meth:`unknown_words`):
        the NLU reads a frame from the words it knows and skips the others, so "seven purple
        dots" would set seven-millimetre point glue.
    trained : Corrector, optional
        A trained corrector to use instead of loading ``data/speech/corrector-NAME.json``
        (the cross-validated calibration of ``speech.train`` gives each fold its own).
    whisper_model : str
        With ``search="whisper"``: ``"tiny.en"`` (the default) or ``"base"``
        (:data:`apprentice.speech.whisper.MODELS`); both use the Whisper corrector and
        agreement rule, fitted on tiny.en's n-best lists.
    second_opinion : str or None
        With ``search="whisper"``: the Whisper model asked when ``whisper_model``'s list does
        not agree enough on the frame it finds best
        (:data:`~apprentice.speech.whisper.SECOND_OPINION`; None, or the same model: the
        operator is asked again at once). Without its package installed it is off, with a
        warning.
    """

    search: str = DEFAULT_SEARCH
    correct: bool = True
    snap: bool = True
    strict: bool = False
    safe_stop: bool = True
    models: DomainModels | None = None
    speaker: str | os.PathLike | None = None
    corrector: str | None = None
    refuse: bool = True
    min_confidence: float = MIN_CONFIDENCE
    agreement: AgreementRule = WHISPER_RULE
    refuse_unknown: bool = True
    trained: Corrector | None = None
    whisper_model: str = "tiny.en"
    second_opinion: str | None = SECOND_OPINION
    _parts: dict = field(default_factory=dict, init=False, repr=False)

    def _part(self, name: str):
        if name not in self._parts:
            if self.models is None:
                self.models = DomainModels.default()
            if name == "recogniser" and self.search == "whisper":
                from apprentice.speech.whisper import WhisperRecogniser

                if self.speaker is not None:
                    raise ValueError("a speaker transform is for pocketsphinx, not for whisper")
                self._parts[name] = WhisperRecogniser(name=self.whisper_model, strict=self.strict)
            elif name == "second":
                from apprentice.speech.whisper import WhisperRecogniser

                model = self.second_opinion
                self._parts[name] = None
                if self.search == "whisper" and model is not None and model != self.whisper_model:
                    self._parts[name] = WhisperRecogniser(name=model, strict=self.strict)
            elif name == "recogniser":
                self._parts[name] = Recogniser(self.models, search=self.search,
                                               strict=self.strict, mllr=self.speaker)  # fmt: skip
            elif name == "corrector":
                self._parts[name] = self.trained or load_corrector(self._corrector_name())
            elif name == "vocabulary":
                from apprentice.dialogue.lexicon import COMMON_WORDS, FILLERS
                from apprentice.speech.whisper import domain_vocabulary

                # the grammar's every word, not only those of the n-gram model's sample of it
                known = {w for s in self.models.sentences("lm") for w in s.split()}
                self._parts[name] = frozenset(known | domain_vocabulary() | COMMON_WORDS | FILLERS)
            elif name == "nlu":
                from apprentice.dialogue.nlu import NLU

                self._parts[name] = NLU()
            else:
                nlu = self._part("nlu")
                self._parts[name] = Snapper(
                    self.models.sentences(), accepts=lambda t: nlu.parse(t).source == "rules"
                )
        return self._parts[name]

    @property
    def recogniser(self):
        """The recogniser (made on first use)."""
        return self._part("recogniser")

    def _corrector_name(self) -> str:
        if self.corrector:
            return self.corrector
        if self.speaker is not None and self.search == "grammar":
            return self.search + ENROLLED
        return self.search

    def post_process(self, nbest: list[str]) -> tuple[str, str, bool]:
        """Correct and snap an n-best list (texts, best first).

        Returns
        -------
        corrected : str
        final : str
        snapped : bool
        """
        if not nbest:
            return "", "", False
        corrected = self._part("corrector").correct(nbest).text if self.correct else nbest[0]
        if not self.snap:
            return corrected, corrected, False
        s = self._part("snapper").snap(corrected)
        if self.safe_stop:
            stop = self._stop_order(nbest[:STOP_WINDOW])
            if stop is not None and not self._is_stop(s.text):
                log.info("heard a stop order among the best hypotheses (%r): stopping", stop)
                return corrected, stop, s.snapped
        return corrected, s.text, s.snapped

    def _is_stop(self, text: str) -> bool:
        return self._part("nlu").parse(text).intent == "stop"

    def _stop_order(self, hypotheses: list[str]) -> str | None:
        """The first hypothesis that is a bare stop order, if any. Of a grammar search only
        the sentences the grammar accepts count: its n-best list also holds paths that stop
        inside the grammar, and "stop the" is the start of "stop the learning", not an order."""
        if self.search == "grammar" and self.models is not None:  # (post_process loaded them)
            hypotheses = [h for h in hypotheses if h in self.models.accepted]
        bare = (h for h in hypotheses if h and set(h.split()) <= STOP_WORDS)
        return next((h for h in bare if self._is_stop(h)), None)

    def understand(self, samples: np.ndarray, rate: int) -> Understanding:
        """Recognise, correct, snap and parse one utterance, shape (n,) or (n, channels)."""
        asked: list[Recognition] = []
        rec = self._part("recogniser").recognise(samples, rate)
        return self._finish(rec, self._second_opinion_of(samples, rate, asked), asked)

    def understand_file(self, path: str | os.PathLike) -> Understanding:
        """As :meth:`understand`, for an audio file."""
        return self.understand(*audio.read_wav(path))

    def _second_opinion_of(self, samples: np.ndarray, rate: int,
                           asked: list[Recognition]) -> SecondOpinion | None:  # fmt: skip
        """The second model's n-best list of this utterance, decoded when called (its
        recognition is appended to ``asked``); None when there is no second model."""
        second = self._part("second")
        if second is None:
            return None

        def recognise() -> tuple[list[str], list[float]]:
            from apprentice.speech.whisper import ModelError

            try:
                rec = second.recognise(samples, rate)
            except ModelError as exc:
                log.warning("no second opinion (%s): asking the operator again", exc)
                self._parts["second"] = None  # not tried again on every utterance
                return [], []
            asked.append(rec)
            return [h.text for h in rec.nbest], [h.score for h in rec.nbest]

        return recognise

    def decide(
        self, nbest: list[str], scores: list[float], second: SecondOpinion | None = None
    ) -> tuple[str, str, bool, float, bool]:
        """Whether to act, and on what: ``(corrected, final, snapped, confidence, refused)``;
        when refused, ``final`` is ``""``.

        A bare stop order among the :data:`STOP_WINDOW` best hypotheses is acted on at once,
        without the corrector (the answer :meth:`post_process` would give with ``safe_stop``,
        sooner: the stop latency); its confidence is then the posterior of those orders.
        Whisper's lists are decided by the agreement of their readings
        (:meth:`readings`, :func:`apprentice.speech.agreement.agree`; ``confidence`` is the
        agreement), and when that finds a frame it cannot act on, by ``second`` (the second
        model's list, :data:`~apprentice.speech.whisper.SECOND_OPINION`) confirming it;
        pocketsphinx's by :meth:`post_process` and :meth:`confidence`.
        """
        if self.safe_stop and self.snap and nbest:
            self._part("snapper")  # loads the models the stop check reads
            stop = self._stop_order(nbest[:STOP_WINDOW])
            if stop is not None:
                post = self._posteriors(nbest, scores)
                bare = [self._stop_order([h]) is not None for h in nbest]
                return stop, stop, False, float(np.sum(post[np.array(bare)])), False
        if self.search == "whisper":
            return self._decide_by_agreement(nbest, scores, second)
        corrected, text, snapped = self.post_process(nbest)
        if not text:
            return corrected, text, snapped, 0.0, False
        frame = self._part("nlu").parse(text)
        confidence = self.confidence(frame, nbest, scores)
        if self._is_stop(text):  # a needless stop costs a restart; a missed one can hurt
            return corrected, text, snapped, confidence, False
        refused = self.refuse and (
            frame.source != "rules"
            or (self.refuse_unknown and bool(self.unknown_words(text)))
            or confidence < self.min_confidence
        )
        if refused:
            log.info("not sure what was said (%r, confidence %.2f): asking again", text, confidence)
        return corrected, "" if refused else text, snapped, confidence, refused

    def _decide_by_agreement(self, nbest: list[str], scores: list[float],
                             second: SecondOpinion | None = None):  # fmt: skip
        """:meth:`decide` for Whisper: the frame most of the n-best mass agrees on, or that a
        second model's list confirms (:func:`~apprentice.speech.agreement.confirms`)."""
        if not nbest:
            return "", "", False, 0.0, False
        readings = self.readings(nbest, scores)
        verdict = agree(readings, self.agreement)
        if verdict.parse is None:  # no hypothesis reads as a complete in-domain command
            corrected, text, snapped = self.post_process(nbest)
            if self.refuse and not self._is_stop(text):
                log.info("nothing in-domain heard in %r: asking again", nbest[:3])
                return corrected, "", snapped, 0.0, True
            return corrected, text, snapped, 0.0, False
        text = verdict.parse.text
        snapped = any(r.corrected is verdict.parse and r.snapped for r in readings)
        refused = self.refuse and not verdict.act and not self._is_stop(text)
        if refused and second is not None:
            theirs = self.readings(*second())
            other = agree(theirs, self.agreement)
            if confirms(verdict, other) and other.parse is not None:
                log.info("a second opinion hears the same (%r, agreement %.2f, its %.2f)",
                         other.parse.text, verdict.agreement, other.agreement)  # fmt: skip
                snapped = any(r.corrected is other.parse and r.snapped for r in theirs)
                return other.parse.text, other.parse.text, snapped, other.agreement, False
        if refused:
            log.info("not sure what was said (%r, agreement %.2f, %.2f per word): asking again",
                     text, verdict.agreement, verdict.word_logprob)  # fmt: skip
        return text, "" if refused else text, snapped, verdict.agreement, refused

    def parse(self, text: str) -> Parse:
        """The NLU's reading of ``text`` for :mod:`apprentice.speech.agreement`: its frame,
        whether its rules gave it, whether every word is known (always, with
        ``refuse_unknown`` off), its coverage: the fraction of its tokens (after the NLU's
        normalisation and delexicalisation) that the rules explaining its frame span
        (:attr:`apprentice.dialogue.nlu.parser.Analysis.explaining`), 0 for a frame read
        from slot words alone (counting the slot values outside the span as covered too was
        measured worse: a wrong hypothesis has slot words as often as a right one), and its
        content coverage (:func:`apprentice.speech.coverage.content_coverage`), which the
        rule's loose readings use. A request frame spanned with the order ("could you | glue
        the head") is neither: its tokens are left out of both counts and of the span, so that
        politeness makes a sentence neither more nor less complete."""
        analysis = self._part("nlu").analyse(text)
        frame = analysis.frame
        assert frame is not None  # analyse always decides one
        spanned = {k for m in analysis.explaining for k in m.order}
        framed = {k for m in analysis.explaining for k in m.tokens} - spanned
        covered = len(spanned) / max(1, len(analysis.delexicalised) - len(framed))
        own = frozenset().union(*(template_words(m.template) for m in analysis.explaining))
        content = content_coverage(analysis.delexicalised, spanned, own, framed)
        known = not (self.refuse_unknown and self.unknown_words(text))
        rules = frame.source == "rules" and frame.intent != "unknown"
        return Parse(text, _frame_key(frame), rules, known, min(1.0, covered),
                     min(1.0, max(content, covered)), len(spanned))  # fmt: skip

    def readings(self, nbest: list[str], scores: list[float]) -> list[Reading]:
        """Each hypothesis of a Whisper n-best list with its posterior, its log-probability
        per word, the NLU's reading of it as heard and, when that differs, of its correction
        (corrected alone and snapped; :meth:`post_process`), unless the correction writes a
        sentence of its own (:func:`_rewrites`). Hypotheses under 1e-4 are left out."""
        post = self._posteriors(nbest, scores)
        out = []
        for h, score, p in zip(nbest, scores, post, strict=True):
            if p < 1e-4:
                continue
            heard = self.parse(h)
            _, fixed, snapped = self.post_process([h])
            mended = fixed and fixed != h and not _rewrites(heard, fixed, snapped)
            corrected = self.parse(fixed) if mended else None
            change = self.phonetic_change([h], fixed) if corrected else 0.0
            logprob = score / (len(h.split()) + 1)
            out.append(Reading(float(p), logprob, heard, corrected, change, snapped))
        return out

    def unknown_words(self, text: str) -> list[str]:
        """The words of ``text`` in neither the domain's sentences (the n-gram model's), the
        NLU's fillers nor its list of common English words."""
        known = self._part("vocabulary")
        return [w for w in text.split() if w not in known]

    @staticmethod
    def phonetic_change(nbest: list[str], text: str) -> float:
        """How unlike anything the recogniser heard ``text`` sounds: the least, over the n-best
        list, of the edit distance between metaphone codes of the words run together, over
        the longer code's length (0: sounds like a hypothesis; 1: like none).

        .. math:: d = \\min_k \\frac{\\operatorname{lev}(m(h_k), m(t))}
                             {\\max(|m(h_k)|, |m(t)|)}
        """
        code = jellyfish.metaphone(text.replace(" ", ""))
        change = 1.0
        for h in nbest:
            other = jellyfish.metaphone(h.replace(" ", ""))
            longest = max(len(code), len(other))
            if longest:
                change = min(change, Levenshtein.distance(code, other) / longest)
        return change

    def _posteriors(self, nbest: list[str], scores: list[float]) -> np.ndarray:
        """P(hypothesis | list): Whisper's from its log-probabilities; pocketsphinx's scores
        are not normalised log-probabilities (a flat softmax over its list), so all its mass
        goes to its 1-best (the confidence then says whether the corrector kept its frame)."""
        from apprentice.speech.asr import Hypothesis
        from apprentice.speech.whisper import posteriors

        if self.search != "whisper":
            return np.eye(len(nbest))[0]
        return posteriors([Hypothesis(t, s) for t, s in zip(nbest, scores, strict=True)])

    def confidence(self, frame, nbest: list[str], scores: list[float]) -> float:
        """Posterior probability of ``frame`` (intent and slots) over the n-best list.

        .. math:: c = \\sum_k P(h_k \\mid \\text{list}) \\, [F(h_k) = F],
                  \\quad P(h_k \\mid \\text{list}) \\propto e^{s_k}

        where :math:`s_k` is hypothesis k's total log-probability and :math:`F(h_k)` the frame the
        NLU reads from it after correction of that hypothesis alone and snapping (for
        pocketsphinx, see :meth:`_posteriors`). Hypotheses under 1e-4 are not parsed.
        """
        if not nbest:
            return 0.0
        post = self._posteriors(nbest, scores)
        key = _frame_key(frame)
        nlu = self._part("nlu")

        def frame_of(h: str) -> tuple:
            return _frame_key(nlu.parse(self.post_process([h])[1]))

        return float(sum(p for h, p in zip(nbest, post, strict=True)
                         if p >= 1e-4 and frame_of(h) == key))  # fmt: skip

    def _finish(self, rec: Recognition, second: SecondOpinion | None = None,
                asked: Sequence[Recognition] = ()) -> Understanding:  # fmt: skip
        corrected, text, snapped, confidence, refused = self.decide(
            [h.text for h in rec.nbest], [h.score for h in rec.nbest], second
        )
        frame = self._part("nlu").parse(text).to_dict() if text else None
        log.debug("heard %r (best of %d), corrected %r, understood %r (confidence %.2f%s)",
                  rec.text, len(rec.nbest), corrected, text, confidence,
                  ", refused" if refused else "")  # fmt: skip
        return Understanding(rec, corrected, text, snapped, frame, confidence, refused,
                             asked[0] if asked else None)  # fmt: skip


#: Words a correction may not drop from a hypothesis no rule reads: they make it a question
#: ("the head or the body") or a refusal ("not").
_KEPT_WORDS = ("or", "not", "never")


def _rewrites(heard: Parse, fixed: str, snapped: bool) -> bool:
    """Whether the correction ``fixed`` of a hypothesis no rule reads (``heard``) writes a
    sentence of its own instead of mending a misheard one: it was snapped onto a domain
    sentence ("how old are you" -> "how are you", a greeting), it drops or adds whole words,
    beyond two heard words made one ("is pacing" -> "spacing"; "the rabbit ears are cute" ->
    "the rabbit robot", a switch of task; "lovely job" -> "launch the job"), or it drops one of
    :data:`_KEPT_WORDS` ("glue the head or the body", asked about, -> "glue the head the
    body")."""
    if heard.span:
        return False
    words, fixed_words = heard.text.split(), fixed.split()
    dropped = any(fixed_words.count(w) < words.count(w) for w in _KEPT_WORDS)
    return snapped or dropped or not len(words) - 1 <= len(fixed_words) <= len(words)


def _frame_key(frame) -> tuple:
    """An NLU frame's :func:`~apprentice.speech.agreement.frame_key`."""
    return frame_key(frame.intent, frame.slots)
