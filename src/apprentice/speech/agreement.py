"""Whether to act on what was heard: the NLU's frames agreed on across Whisper's n-best list.

Each hypothesis of the n-best list is read by the NLU twice at most: as Whisper wrote it, and,
only when that reading is not a *complete* in-domain parse, after correction and snapping. A
reading is complete when the NLU's rules (not its fallback classifier) give it an intent, it has
no word the domain does not know, and the rule that matched covers at least
:attr:`AgreementRule.min_coverage` of its tokens (a frame read from a lone slot word, "let the
learn model for the bear" -> switch to the bear, covers nothing), or, short of that, when it is
*loose*: its rule spans at least :attr:`AgreementRule.min_loose_span` tokens and its content
coverage (:mod:`apprentice.speech.coverage`: "could you", "for me", slot values outside the
span do not count against it) reaches :attr:`AgreementRule.min_content_coverage`; a frame of
:data:`MOVING_INTENTS` that loose readings support needs
:attr:`AgreementRule.loose_moving_agreement`; only a hypothesis as heard may be loose. Each
hypothesis supports the frame of its reading with its posterior probability, a corrected reading
with
:attr:`AgreementRule.corrected_weight` of it:

.. math:: A(F) = \\sum_k P(h_k \\mid \\text{list}) \\, w_k \\, [F(r_k) = F],
          \\qquad w_k = \\begin{cases} 1 & r_k = h_k \\text{ complete} \\\\
          \\lambda & r_k = \\operatorname{correct}(h_k) \\text{ complete} \\\\
          0 & \\text{otherwise} \\end{cases}

The frame :math:`F^* = \\arg\\max_F A(F)` is acted on when its agreement reaches
:attr:`AgreementRule.min_agreement` and the best log-probability per word among the hypotheses
supporting it reaches :attr:`AgreementRule.min_word_logprob`; otherwise the robot asks again.
So hypotheses that disagree on a slot value split the mass between two frames, and neither may
reach the threshold: an unsure slot is a question, not a guess.

This module is the arithmetic only (no NLU, no corrector): :class:`Reading` holds what the
pipeline (:meth:`apprentice.speech.pipeline.SpeechPipeline.readings`) found for a hypothesis.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass

#: A frame as a comparable key: ``(intent, ((slot, value), ...))``.
FrameKey = Hashable


def frame_key(intent: str, slots: Mapping[str, object]) -> tuple:
    """A frame as a :data:`FrameKey`: its intent and its slots sorted, values as strings (so
    ``20`` and ``20.0`` read from different sentences compare as the NLU wrote them)."""
    return intent, tuple(sorted((k, str(v)) for k, v in slots.items()))


#: Intents whose command moves the arm (it glues, or goes on gluing).
MOVING_INTENTS = frozenset({"execute", "restart", "resume", "repeat"})


@dataclass(frozen=True)
class Parse:
    """The NLU's reading of one sentence.

    Attributes
    ----------
    text : str
        The sentence read.
    key : hashable
        Its frame's intent and slots (:func:`frame_key`).
    rules : bool
        The NLU's rules gave the intent (not its fallback classifier), and it is not
        ``"unknown"``.
    known : bool
        Every word is one the domain knows (or unknown words are not refused).
    coverage : float
        Fraction of the sentence's tokens the matched rule spans (0 for a frame read from slot
        words alone), in [0, 1].
    content_coverage : float
        The same over content words only (:func:`apprentice.speech.coverage.content_coverage`:
        "could you", "for me", "a bit" outside the span do not count), in [coverage, 1].
    span : int
        How many tokens the matched rule spans.
    """

    text: str
    key: FrameKey
    rules: bool
    known: bool
    coverage: float
    content_coverage: float = 0.0
    span: int = 0

    @property
    def intent(self) -> str:
        """The frame's intent (the first element of :attr:`key`)."""
        return _intent(self.key)


@dataclass(frozen=True)
class Reading:
    """One hypothesis of the n-best list and what the NLU read from it.

    Attributes
    ----------
    posterior : float
        P(hypothesis | list), in [0, 1].
    word_logprob : float
        The hypothesis's log-probability per word (total / (words + 1)).
    heard : Parse
        The hypothesis as Whisper wrote it.
    corrected : Parse or None
        After correction and snapping (None when the hypothesis was complete as heard, or its
        correction changed nothing).
    change : float
        Phonetic change from the hypothesis to the corrected sentence, in [0, 1].
    snapped : bool
        The corrected sentence was snapped onto a domain sentence.
    """

    posterior: float
    word_logprob: float
    heard: Parse
    corrected: Parse | None = None
    change: float = 0.0
    snapped: bool = False


@dataclass(frozen=True)
class AgreementRule:
    """The thresholds of the decision (see the module docstring).

    Attributes
    ----------
    min_agreement : float
        Least agreement :math:`A(F^*)` to act.
    min_word_logprob : float
        Least log-probability per word of the best hypothesis supporting :math:`F^*`.
    min_coverage : float
        Least fraction of a reading's tokens its rule must cover to count as complete.
    corrected_weight : float
        :math:`\\lambda`, the weight of a reading made complete by the corrector.
    max_change : float
        Most phonetic change a corrected reading may have from its hypothesis.
    min_content_coverage : float or None
        A reading short of ``min_coverage`` is complete (*loose*) when its content coverage
        reaches this; None: no reading is loose.
    loose_moving_agreement : float
        Least agreement to act on a frame of :data:`MOVING_INTENTS` that loose readings
        support (a command that moves the arm is not acted on a loose guess).
    min_loose_span : int
        Least tokens a loose reading's rule must span (one word, "start", "again", explains
        little of a longer sentence).
    """

    min_agreement: float = 0.5
    min_word_logprob: float = -1.0
    min_coverage: float = 0.6
    corrected_weight: float = 1.0
    max_change: float = 0.3
    min_content_coverage: float | None = None
    loose_moving_agreement: float = 0.9
    min_loose_span: int = 2

    def complete(self, parse: Parse | None) -> bool:
        """Whether ``parse`` is a complete in-domain reading under this rule (strict or
        loose)."""
        return self.strict(parse) or self.loose(parse)

    def strict(self, parse: Parse | None) -> bool:
        """Whether ``parse`` is complete by its token coverage."""
        return (
            parse is not None
            and parse.rules
            and parse.known
            and parse.coverage >= self.min_coverage
        )

    def loose(self, parse: Parse | None) -> bool:
        """Whether ``parse`` is complete by its content coverage only."""
        return (
            self.min_content_coverage is not None
            and parse is not None
            and parse.rules
            and parse.known
            and parse.coverage < self.min_coverage
            and parse.span >= self.min_loose_span
            and parse.content_coverage >= self.min_content_coverage
        )

    def support(
        self, reading: Reading, heard: frozenset[FrameKey] = frozenset()
    ) -> tuple[Parse | None, float]:
        """The parse a hypothesis supports and its weight :math:`w_k` (None, 0: none). Only a
        hypothesis as heard may be loose on its own: a correction is complete by its token
        coverage ("sorry could you repeat that", corrected into "contour could you repeat
        that", would ask again about the outline), or loosely when it gives a frame that some
        hypothesis of the list, as heard, already gives completely (``heard``): it then only
        adds to what was heard, never makes a new command (a command with several slots is
        loose by token coverage: "glue the outside at ... in continuous mode", corrected into
        the 1-best "glue the outline at ...", counts for it)."""
        if self.complete(reading.heard):
            return reading.heard, 1.0
        corrected = reading.corrected
        if corrected is None or reading.change > self.max_change:
            return None, 0.0
        if self.strict(corrected) or (self.complete(corrected) and corrected.key in heard):
            return corrected, self.corrected_weight
        return None, 0.0


@dataclass(frozen=True)
class Verdict:
    """The decision over one n-best list.

    Attributes
    ----------
    parse : Parse or None
        The reading of :math:`F^*` from its best-supported hypothesis (None: nothing complete).
    agreement : float
        :math:`A(F^*)`, 0 when nothing is complete.
    word_logprob : float
        The best log-probability per word among the hypotheses supporting :math:`F^*`.
    act : bool
        Whether the thresholds are met.
    """

    parse: Parse | None
    agreement: float
    word_logprob: float
    act: bool


def agree(readings: Sequence[Reading], rule: AgreementRule) -> Verdict:
    """The frame most of the n-best mass agrees on, and whether to act on it."""
    mass: dict[FrameKey, float] = {}
    best: dict[FrameKey, tuple[float, Parse]] = {}  # strongest support and its parse
    logprob: dict[FrameKey, float] = {}
    loose: set[FrameKey] = set()
    heard = frozenset(r.heard.key for r in readings if rule.complete(r.heard))
    for reading in readings:
        parse, weight = rule.support(reading, heard)
        if parse is None or weight <= 0:
            continue
        if rule.loose(parse):
            loose.add(parse.key)
        w = reading.posterior * weight
        mass[parse.key] = mass.get(parse.key, 0.0) + w
        if parse.key not in best or w > best[parse.key][0]:
            best[parse.key] = (w, parse)
        logprob[parse.key] = max(logprob.get(parse.key, -float("inf")), reading.word_logprob)
    if not mass:
        return Verdict(None, 0.0, -float("inf"), False)
    key = max(mass, key=lambda k: (mass[k], best[k][0]))
    least = rule.min_agreement
    if key in loose and best[key][1].intent in MOVING_INTENTS:
        least = max(least, rule.loose_moving_agreement)
    act = mass[key] >= least and logprob[key] >= rule.min_word_logprob
    return Verdict(best[key][1], mass[key], logprob[key], act)


def confirms(first: Verdict, second: Verdict) -> bool:
    """Whether a second model's verdict on the same utterance settles a first model's doubt:
    the first found a frame :math:`F^*` but not enough agreement to act on it, and the second
    acts on that same frame under the same rule. Two models that hear the same command from
    their own n-best lists are evidence one list is not; a second model's command that the
    first did not find best confirms nothing."""
    return (
        first.parse is not None
        and not first.act
        and second.act
        and second.parse is not None
        and second.parse.key == first.parse.key
    )


@dataclass(frozen=True)
class Case:
    """One utterance for :func:`figures`: its readings and the frame that was said."""

    readings: tuple[Reading, ...]
    gold: FrameKey
    stop: bool = False  # a bare stop order was among the best hypotheses (acted on at once)
    stop_key: FrameKey | None = None


def outcome(case: Case, rule: AgreementRule) -> str:
    """``"right"``, ``"refused"`` or ``"wrong"`` (a confident wrong command) for ``case``; a
    refusal of what is no command (gold intent ``"unknown"``) is right."""
    if case.stop:
        return "right" if case.stop_key == case.gold else "wrong"
    verdict = agree(case.readings, rule)
    if not verdict.act or verdict.parse is None:
        return "right" if _intent(case.gold) == "unknown" else "refused"
    return "right" if verdict.parse.key == case.gold else "wrong"


def _intent(key: FrameKey) -> str:
    return str(key[0]) if isinstance(key, tuple) and key else ""


def figures(cases: Iterable[Case], rule: AgreementRule) -> tuple[float, float, float]:
    """(intent+slot %, refused %, confident wrong %) of ``cases`` under ``rule``; a refusal
    counts as wrong in intent+slot. Nothing heard counts as refused."""
    counts = {"right": 0, "refused": 0, "wrong": 0}
    n = 0
    for case in cases:
        counts[outcome(case, rule)] += 1
        n += 1
    n = max(n, 1)
    return 100 * counts["right"] / n, 100 * counts["refused"] / n, 100 * counts["wrong"] / n
