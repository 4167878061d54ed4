"""A statistical corrector of recognition errors, trained on the recogniser's own n-best lists.

The paper corrects the recogniser with a phrase-based machine translation system trained on
n-best output against the reference sentences. This is that system, small:

1. **Alignment.** Each training hypothesis is aligned to its reference by edit distance
   (:func:`apprentice.speech.align.align`).
2. **Phrase table.** Every run of up to ``max_phrase`` hypothesis words in the alignment, with the
   reference words aligned to it, is a phrase pair. Relative frequencies give the direct
   :math:`P(r \\mid h)` and the noisy-channel :math:`P(h \\mid r)` probabilities.
3. **Phonetic candidates.** A hypothesis word never seen in training may still be a domain word
   misheard: domain words with the same (or a one-edit) metaphone code are offered too.
4. **Decoding.** Monotone phrase-based beam search over each n-best entry, with a log-linear score

   .. math::

       s = \\lambda_d \\log P(r \\mid h) + \\lambda_i \\log P(h \\mid r)
           + \\lambda_{lm} \\log P_{LM}(r) + \\lambda_w |r| - \\lambda_k k

   where :math:`P_{LM}` is the domain trigram model and :math:`k` the rank in the n-best list.
   The best-scoring output over the whole n-best list wins.
5. **Tuning.** How many n-best entries per utterance the phrase pairs are counted from, a
   pseudo-count towards leaving each phrase unchanged (an identity prior that a rewrite must
   out-count), whether to keep the content words protected (when some are given), and then
   the weights are chosen by coordinate search on a held-out part of the
   training utterances (whole voices, when the voices are given), minimising word errors.
"""

from __future__ import annotations

import json
import logging
import math
import os
import random
from collections import defaultdict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import asdict, dataclass, field
from functools import cache

import jellyfish
from rapidfuzz.distance import Levenshtein

from apprentice.fileio import write_text_atomic
from apprentice.speech.align import align, word_errors
from apprentice.speech.ngram import WittenBellLM

log = logging.getLogger(__name__)

#: One training example: the n-best texts of an utterance, best first, and its reference.
Example = tuple[Sequence[str], str]


@dataclass
class Weights:
    """Log-linear weights of the corrector's score (see the module docstring)."""

    direct: float = 1.0
    inverse: float = 0.5
    lm: float = 1.0
    word: float = 0.0
    rank: float = 0.5


@dataclass(frozen=True)
class Correction:
    """The corrector's answer.

    Attributes
    ----------
    text : str
        The corrected sentence.
    rank : int
        Which n-best entry it was decoded from (0 = 1-best).
    score : float
        Its log-linear score.
    """

    text: str
    rank: int
    score: float


def phrase_pairs(hyp: Sequence[str], ref: Sequence[str], max_phrase: int = 3):
    """Phrase pairs consistent with the edit-distance alignment of ``hyp`` to ``ref``.

    Yields
    ------
    (tuple of str, tuple of str)
        A run of 1..``max_phrase`` hypothesis words and the reference words aligned to it.
    """
    cols = align(hyp, ref)
    for a in range(len(cols)):
        n_src = 0
        for b in range(a, len(cols)):
            n_src += cols[b][0] is not None
            if n_src > max_phrase or b - a > max_phrase:
                break
            if n_src == 0:
                continue
            src = tuple(h for h, _ in cols[a : b + 1] if h is not None)
            tgt = tuple(r for _, r in cols[a : b + 1] if r is not None)
            yield src, tgt


@dataclass
class Corrector:
    """Phrase-based corrector of n-best lists.

    Parameters
    ----------
    max_phrase : int
        Longest source phrase, in words.
    max_options : int
        Translations kept per source phrase (the most frequent).
    beam : int
        Partial hypotheses kept per source position.
    max_nbest : int
        How many n-best entries are decoded.
    learn_nbest : int
        How many n-best entries of each training utterance the phrase pairs are counted from
        (tuned: 1, 2 or ``max_nbest``). The lower entries are mostly wrong by construction, so
        counting them all makes every phrase look confusable with every other ("hello" heard
        for "no", "stop", "help"...).
    identity_prior : float
        Pseudo-count added to every source phrase's identity translation.
    protected : frozenset of str
        Content words (numbers, workpiece and part names, the intents' key verbs:
        :func:`content_words`) that a phrase pair may neither delete, replace nor bring in
        without acoustic evidence: a pair changing one, or dropping any word but a filler,
        must sound like what it replaces (:func:`phrases_sound_alike`). Statistics of a few
        training voices are no evidence that a *right* "teach" or "twenty five" was said
        otherwise; "glue the outline" -> "the outline" turns a command into another, and
        "take the man" -> "take" a question into a guess. Empty: no constraint. Tuning
        drops the protection when the held-out voices make fewer word errors without it.
    seed : int
        Seed of the train/held-out split used for tuning.
    """

    max_phrase: int = 3
    max_options: int = 6
    beam: int = 8
    max_nbest: int = 5
    learn_nbest: int = 5
    identity_prior: float = 0.0
    protected: frozenset[str] = frozenset()
    seed: int = 0
    weights: Weights = field(default_factory=Weights)

    # ------------------------------------------------------------------ training
    def fit(
        self,
        examples: Sequence[Example],
        lm: WittenBellLM,
        tune: bool = True,
        groups: Sequence[Hashable] | None = None,
    ) -> Corrector:
        """Learn the phrase table from ``examples`` and tune the weights; returns self.

        Parameters
        ----------
        examples : sequence of (sequence of str, str)
            n-best texts (best first) and the reference sentence, all in spoken form.
        lm : WittenBellLM
            The domain language model.
        tune : bool
            Tune :attr:`weights` on a held-out fifth of the examples.
        groups : sequence, optional
            One label per example (the speaker's voice). When given, the held-out fifth is
            made of whole groups, so that the weights are tuned, as the corrector is used, on
            voices its phrase table has not heard: tuned on held-out utterances of the training
            voices, the corrector trusts rewrites that only those voices need.
        """
        if not examples:
            raise ValueError("Corrector.fit needs at least one (n-best, reference) example")
        if groups is not None and len(groups) != len(examples):
            raise ValueError(
                f"groups must give one label per example: {len(groups)} labels, "
                f"{len(examples)} examples"
            )
        self.lm_ = lm
        held_out = self._held_out(len(examples), groups) if tune else set()
        held = [examples[i] for i in sorted(held_out)]
        train = [x for i, x in enumerate(examples) if i not in held_out]
        self._count(train)
        if held:
            self._tune(held, train)
        self._count(examples)  # final table from every example
        return self

    def _held_out(self, n: int, groups: Sequence[Hashable] | None) -> set[int]:
        """Indices of the tuning examples: a fifth of them, or of the groups (none below 20)."""
        rng = random.Random(self.seed)
        if groups is None:
            order = list(range(n))
            rng.shuffle(order)
            return set(order[: n // 5]) if n >= 20 else set()
        labels = sorted(set(groups), key=str)
        if len(labels) < 2:
            return set()
        rng.shuffle(labels)
        chosen = set(labels[: max(1, len(labels) // 5)])
        return {i for i, g in enumerate(groups) if g in chosen}

    def _count(self, examples: Sequence[Example]) -> None:
        pair_counts: dict[tuple, dict[tuple, int]] = defaultdict(lambda: defaultdict(int))
        for nbest, ref in examples:
            r = ref.split()
            for hyp in list(nbest)[: self.learn_nbest]:
                for src, tgt in phrase_pairs(hyp.split(), r, self.max_phrase):
                    pair_counts[src][tgt] += 1
        self._set_table(pair_counts)

    def _set_table(self, pair_counts) -> None:
        tgt_totals: dict[tuple, float] = defaultdict(float)
        for src, options in pair_counts.items():
            tgt_totals[src] += self.identity_prior
            for tgt, k in options.items():
                tgt_totals[tgt] += k
        table = {}
        for src, counted in pair_counts.items():
            # a Dirichlet prior towards leaving the phrase as it is: a rewrite must be seen more
            # often than ``identity_prior`` times before it can beat the identity
            options = dict(counted)
            if self.identity_prior > 0:
                options[src] = options.get(src, 0) + self.identity_prior
            options = {t: k for t, k in options.items() if self.keeps_content(src, t)}
            if not options:  # every rewrite seen would change a content word
                options = {src: 1.0}
            total = sum(options.values())
            best = sorted(options.items(), key=lambda kv: -kv[1])[: self.max_options]
            table[src] = [
                (tgt, math.log(k / total), math.log(k / max(tgt_totals[tgt], k))) for tgt, k in best
            ]
        self.table_ = table
        self.counts_ = {src: dict(opts) for src, opts in pair_counts.items()}
        self.vocabulary_ = sorted(self.lm_.vocabulary_ - {"</s>"})
        self._phonetic: dict[str, list[str]] = defaultdict(list)
        for w in self.vocabulary_:
            self._phonetic[jellyfish.metaphone(w)].append(w)

    def keeps_content(self, src: Sequence[str], tgt: Sequence[str]) -> bool:
        """Whether rewriting ``src`` as ``tgt`` leaves the :attr:`protected` words alone and
        drops no word but fillers, or else sounds like it (:func:`phrases_sound_alike`): the
        acoustic evidence a change of content needs. (Always true when nothing is protected.)"""
        if not self.protected:
            return True
        changed = {w for w in src if w not in tgt} | {w for w in tgt if w not in src}
        shortened = len(tgt) < len(src) and any(w not in tgt and w not in _fillers() for w in src)
        return (not changed & self.protected and not shortened) or phrases_sound_alike(src, tgt)

    def _tune(self, held: Sequence[Example], train: Sequence[Example]) -> None:
        grid = {
            "lm": (0.25, 0.5, 1.0, 2.0),
            "inverse": (0.0, 0.5, 1.0),
            "word": (-1.0, 0.0, 1.0),
            "rank": (0.0, 0.5, 1.5, 4.0),
        }
        best = self._errors(held)
        # the shape of the phrase table first: how deep it is counted, the identity prior, and
        # whether protecting the content words pays; then the weights
        for depth in sorted({1, 2, self.max_nbest} - {self.learn_nbest}):
            best = self._keep_if_better(self, "learn_nbest", depth, held, best,
                                        lambda: self._count(train))  # fmt: skip
        self._count(train)

        def table() -> None:
            self._set_table(self.counts_)

        for prior in (3.0, 10.0):
            best = self._keep_if_better(self, "identity_prior", prior, held, best, table)
        if self.protected:
            best = self._keep_if_better(self, "protected", frozenset(), held, best, table)
        table()
        for name, values in grid.items():
            for value in values:
                best = self._keep_if_better(self.weights, name, value, held, best)
        log.info("corrector counted from the %d best, identity prior %g, %d protected words, "
                 "weights %s: %d errors on %d held out", self.learn_nbest, self.identity_prior,
                 len(self.protected), self.weights, best, len(held))  # fmt: skip

    def _keep_if_better(self, target: object, name: str, value: object,
                        held: Sequence[Example], best: int,
                        rebuild: Callable[[], None] = lambda: None) -> int:  # fmt: skip
        """Set ``target.name = value`` (then ``rebuild()``), keep it if the word errors on
        ``held`` fall below ``best`` and undo it otherwise; returns the best error count."""
        old = getattr(target, name)
        setattr(target, name, value)
        rebuild()
        errors = self._errors(held)
        if errors < best:
            return errors
        setattr(target, name, old)
        return best

    def _errors(self, held: Sequence[Example]) -> int:
        decode = cache(self._decode_one)  # the n-best lists of one sentence repeat hypotheses
        return sum(
            word_errors(self._best(nb, decode).text.split(), ref.split()) for nb, ref in held
        )

    # ------------------------------------------------------------------ decoding
    def _candidates(self, src: tuple[str, ...]):
        """(target, log direct, log inverse) options for a source phrase."""
        options = self.table_.get(src)
        if options is not None:
            return options
        if len(src) > 1:
            return []
        word = src[0]
        out = [(src, 0.0, 0.0)]
        code = jellyfish.metaphone(word)
        for other_code, words in self._phonetic.items():
            if _codes_alike(code, other_code):
                out += [((w,), math.log(0.1), math.log(0.1)) for w in words if w != word]
        return out

    def _decode_one(self, hyp: str) -> tuple[float, list[str]]:
        """Best (score, output words) for one hypothesis text, rank term excluded."""
        words = hyp.split()
        w = self.weights
        lm = self.lm_
        # position -> {lm context: (score, output)}
        stacks: list[dict[tuple, tuple[float, list[str]]]] = [{} for _ in range(len(words) + 1)]
        stacks[0][("<s>",)] = (0.0, [])
        for i in range(len(words)):
            if not stacks[i]:
                continue
            states = sorted(stacks[i].items(), key=lambda kv: -kv[1][0])[: self.beam]
            for length in range(1, min(self.max_phrase, len(words) - i) + 1):
                options = self._candidates(tuple(words[i : i + length]))
                for tgt, ld, li in options:
                    base = w.direct * ld + w.inverse * li + w.word * len(tgt)
                    for ctx, (score, out) in states:
                        s = score + base
                        c = ctx
                        for t in tgt:
                            s += w.lm * math.log(lm.prob(t, c))
                            c = (*c, t)[-2:]
                        stack = stacks[i + length]
                        if c not in stack or stack[c][0] < s:
                            stack[c] = (s, out + list(tgt))
        final = [
            (score + w.lm * math.log(lm.prob("</s>", ctx)), out)
            for ctx, (score, out) in stacks[-1].items()
            if out  # something was heard: the correction is never the empty sentence
        ]
        return max(final, key=lambda so: so[0]) if final else (-math.inf, [])

    def _best(
        self, nbest: Sequence[str], decode: Callable[[str], tuple[float, list[str]]]
    ) -> Correction:
        best = Correction("", -1, -math.inf)
        for rank, hyp in enumerate(list(nbest)[: self.max_nbest]):
            score, out = decode(hyp)
            score -= self.weights.rank * rank
            if score > best.score:
                best = Correction(" ".join(out), rank, score)
        return best

    def correct(self, nbest: Sequence[str]) -> Correction:
        """Correct an n-best list (texts, best first) into one sentence."""
        return self._best(nbest, self._decode_one)

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | os.PathLike) -> None:
        """Write the trained corrector (phrase counts, weights, language model) as JSON."""
        data = {
            "config": {k: getattr(self, k) for k in ("max_phrase", "max_options", "beam",
                                                     "max_nbest", "learn_nbest",
                                                     "identity_prior", "seed")}
                      | {"protected": sorted(self.protected)},
            "weights": asdict(self.weights),
            "phrases": [[list(s), [[list(t), k] for t, k in o.items()]]
                        for s, o in self.counts_.items()],
            "lm": self.lm_.to_dict(),
        }  # fmt: skip
        write_text_atomic(path, json.dumps(data))

    @classmethod
    def load(cls, path: str | os.PathLike) -> Corrector:
        """Read a corrector written by :meth:`save`."""
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
        config = dict(data["config"])
        config["protected"] = frozenset(config.get("protected", ()))
        self = cls(**config, weights=Weights(**data["weights"]))
        self.lm_ = WittenBellLM.from_dict(data["lm"])
        counts = {tuple(s): {tuple(t): k for t, k in opts} for s, opts in data["phrases"]}
        self._set_table(counts)
        return self


def _codes_alike(a: str, b: str) -> bool:
    """Metaphone codes equal, or (codes of 3 letters or more) one edit apart."""
    return Levenshtein.distance(a, b) <= (0 if len(a) < 3 else 1)


def phrases_sound_alike(a: Sequence[str], b: Sequence[str]) -> bool:
    """Whether two phrases sound alike: the metaphone codes of the words run together are at
    most a quarter of the longer code's letters apart, or one ("to" ~ "two", "work these" ~
    "workpiece", "work please" ~ "workpiece please", "seventeen" ~ "seventy"; not "twenty
    five" ~ "twenty", "teach the" ~ "the", "start now" ~ "stop")."""
    ca, cb = jellyfish.metaphone("".join(a)), jellyfish.metaphone("".join(b))
    return Levenshtein.distance(ca, cb) <= max(1, max(len(ca), len(cb)) // 4)


#: The key verbs and particles of the NLU's intents (of its grammar,
#: :mod:`apprentice.dialogue.nlu.grammar`): dropping or inventing one turns a command into
#: another.
KEY_WORDS = frozenset(
    """glue teach reteach teaching learn learning stop start repeat again yes no not take load
    use set increase decrease faster slower undo cancel resume restart continue finish done
    show""".split()
)


@cache
def _fillers() -> frozenset[str]:
    """The NLU's filler words ("please", "really"...), which a corrector may drop."""
    from apprentice.dialogue.lexicon import FILLERS

    return FILLERS


def content_words() -> frozenset[str]:
    """The words a corrector must not change without acoustic evidence: the NLU lexicon's
    numbers, ordinals, figurines, workpiece nouns, parts and glue types, and :data:`KEY_WORDS`."""
    from apprentice.dialogue import lexicon

    phrases = [*lexicon.NUMBER_WORDS, *lexicon.ORDINALS, *lexicon.FIGURINE_ALIASES,
               *lexicon.FIGURINE_NOUNS, *lexicon.PARTS, *lexicon.GLUE_TYPES, "hundred"]  # fmt: skip
    return frozenset(p for p in phrases if " " not in p) | KEY_WORDS
