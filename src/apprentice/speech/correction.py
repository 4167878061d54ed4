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
   out-count), and then the weights are chosen by coordinate search on a held-out part of the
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
    seed : int
        Seed of the train/held-out split used for tuning.
    """

    max_phrase: int = 3
    max_options: int = 6
    beam: int = 8
    max_nbest: int = 5
    learn_nbest: int = 5
    identity_prior: float = 0.0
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
            total = sum(options.values())
            best = sorted(options.items(), key=lambda kv: -kv[1])[: self.max_options]
            table[src] = [
                (tgt, math.log(k / total), math.log(k / tgt_totals[tgt])) for tgt, k in best
            ]
        self.table_ = table
        self.counts_ = {src: dict(opts) for src, opts in pair_counts.items()}
        self.vocabulary_ = sorted(self.lm_.vocabulary_ - {"</s>"})
        self._phonetic: dict[str, list[str]] = defaultdict(list)
        for w in self.vocabulary_:
            self._phonetic[jellyfish.metaphone(w)].append(w)

    def _tune(self, held: Sequence[Example], train: Sequence[Example]) -> None:
        grid = {
            "lm": (0.25, 0.5, 1.0, 2.0),
            "inverse": (0.0, 0.5, 1.0),
            "word": (-1.0, 0.0, 1.0),
            "rank": (0.0, 0.5, 1.5, 4.0),
        }
        best = self._errors(held)
        # the shape of the phrase table first: how deep it is counted, then the identity prior
        for depth in sorted({1, 2, self.max_nbest} - {self.learn_nbest}):
            old_depth = self.learn_nbest
            self.learn_nbest = depth
            self._count(train)
            errors = self._errors(held)
            if errors < best:
                best = errors
            else:
                self.learn_nbest = old_depth
        self._count(train)
        for prior in (3.0, 10.0):
            old_prior = self.identity_prior
            self.identity_prior = prior
            self._set_table(self.counts_)
            errors = self._errors(held)
            if errors < best:
                best = errors
            else:
                self.identity_prior = old_prior
        self._set_table(self.counts_)
        for name, values in grid.items():
            for value in values:
                old = getattr(self.weights, name)
                setattr(self.weights, name, value)
                errors = self._errors(held)
                if errors < best:
                    best = errors
                else:
                    setattr(self.weights, name, old)
        log.info("corrector counted from the %d best, identity prior %g, weights %s: "
                 "%d errors on %d held out", self.learn_nbest, self.identity_prior,
                 self.weights, best, len(held))  # fmt: skip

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
            if Levenshtein.distance(code, other_code) <= (0 if len(code) < 3 else 1):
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
                                                     "identity_prior", "seed")},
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
        self = cls(**data["config"], weights=Weights(**data["weights"]))
        self.lm_ = WittenBellLM.from_dict(data["lm"])
        counts = {tuple(s): {tuple(t): k for t, k in opts} for s, opts in data["phrases"]}
        self._set_table(counts)
        return self
