"""A small interpolated Witten-Bell n-gram language model that writes ARPA files.

One model serves twice: written as ARPA it is pocketsphinx's domain language model, and in memory it
scores the corrector's candidate sentences.

.. math::

    P(w \\mid h) = \\frac{c(h, w) + T(h)\\, P(w \\mid h')}{c(h) + T(h)}

with :math:`c(h)` the count of the context :math:`h`, :math:`T(h)` the number of distinct words seen
after it and :math:`h'` the context shortened by its oldest word (Witten & Bell 1991; Chen & Goodman
1998, section 2.4). The recursion ends in a uniform distribution over the vocabulary plus ``<unk>``.
Because an unseen word's probability is exactly :math:`\\lambda(h) P(w \\mid h')` with
:math:`\\lambda(h) = T(h) / (c(h) + T(h))`, :math:`\\lambda(h)` is the ARPA back-off weight.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Iterable, Sequence

from apprentice.fileio import write_text_atomic

BOS, EOS, UNK = "<s>", "</s>", "<unk>"


class WittenBellLM:
    """Interpolated Witten-Bell n-gram model.

    Parameters
    ----------
    order : int
        Longest n-gram (3 = trigram).

    Attributes
    ----------
    counts_ : list of dict
        ``counts_[n]`` maps (n+1)-gram tuples to counts.
    vocabulary_ : set of str
        Words seen in training, plus ``</s>``.
    """

    def __init__(self, order: int = 3) -> None:
        self.order = order

    def fit(self, sentences: Iterable[Sequence[str]]) -> WittenBellLM:
        """Count n-grams in tokenised sentences; returns self."""
        if not isinstance(self.order, int) or self.order < 1:
            raise ValueError(f"order must be a positive int, got {self.order!r}")
        counts: list[defaultdict[tuple[str, ...], int]] = [
            defaultdict(int) for _ in range(self.order)
        ]
        n_sentences = 0
        for sent in sentences:
            words = [BOS, *sent, EOS]
            if any(not w or w in (BOS, EOS) for w in sent):
                raise ValueError(f"sentence {list(sent)!r} has an empty word or a boundary mark")
            n_sentences += 1
            for i in range(1, len(words)):
                for n in range(self.order):
                    if i - n < 0:
                        break
                    counts[n][tuple(words[i - n : i + 1])] += 1
        if n_sentences == 0:
            raise ValueError("cannot fit a language model to no sentences")
        return self._set_counts([dict(c) for c in counts])

    def _set_counts(self, counts: list[dict[tuple, int]]) -> WittenBellLM:
        self.counts_ = counts
        context_total: dict[tuple, int] = defaultdict(int)
        context_types: dict[tuple, int] = defaultdict(int)
        for c in self.counts_:
            for gram, k in c.items():
                context_total[gram[:-1]] += k
                context_types[gram[:-1]] += 1
        self._total = dict(context_total)
        self._types = dict(context_types)
        self.vocabulary_ = {g[0] for g in self.counts_[0]}
        self._uniform = 1.0 / (len(self.vocabulary_) + 1)  # + <unk>
        self._cache: dict[tuple, float] = {}
        return self

    def to_dict(self) -> dict:
        """The n-gram counts as a JSON-ready dictionary (see :meth:`from_dict`)."""
        return {
            "order": self.order,
            "counts": [[[list(g), k] for g, k in c.items()] for c in self.counts_],
        }

    @classmethod
    def from_dict(cls, data: dict) -> WittenBellLM:
        """A model from :meth:`to_dict` output."""
        model = cls(int(data["order"]))
        return model._set_counts([{tuple(g): int(k) for g, k in c} for c in data["counts"]])

    def backoff(self, context: tuple) -> float:
        """:math:`\\lambda(h)`, the weight given to the shorter context (1 for unseen contexts)."""
        total = self._total.get(context)
        if total is None:
            return 1.0
        types = self._types[context]
        return types / (total + types)

    def prob(self, word: str, context: Sequence[str] = ()) -> float:
        """:math:`P(w \\mid h)`; only the last ``order - 1`` words of ``context`` are used."""
        h = tuple(context)[-(self.order - 1) :] if self.order > 1 else ()
        key = (*h, word)
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        lower = self.prob(word, h[1:]) if h else self._uniform
        total = self._total.get(h)
        if total is None:
            p = lower
        else:
            types = self._types[h]
            p = (self.counts_[len(h)].get(key, 0) + types * lower) / (total + types)
        self._cache[key] = p
        return p

    def sentence_logprob(self, words: Sequence[str]) -> float:
        """Natural-log probability of a whole sentence including ``</s>``."""
        seq = [BOS, *words, EOS]
        return sum(
            math.log(self.prob(seq[i], seq[max(0, i - self.order + 1) : i]))
            for i in range(1, len(seq))
        )

    def write_arpa(self, path: str | os.PathLike) -> None:
        """Write the model in ARPA format (atomically) for pocketsphinx."""
        sections: list[list[str]] = []
        for n, grams in enumerate(self.counts_):
            lines = []
            entries = sorted(grams)
            if n == 0:
                entries = [(BOS,), *entries]
            for gram in entries:
                lp = -99.0 if gram == (BOS,) else math.log10(self.prob(gram[-1], gram[:-1]))
                line = f"{lp:.6f}\t{' '.join(gram)}"
                if n < self.order - 1 and gram in self._total:
                    line += f"\t{math.log10(self.backoff(gram)):.6f}"
                lines.append(line)
            sections.append(lines)
        out = ["", "\\data\\"]
        out += [f"ngram {n + 1}={len(lines)}" for n, lines in enumerate(sections)]
        for n, lines in enumerate(sections):
            out += ["", f"\\{n + 1}-grams:", *lines]
        out += ["", "\\end\\", ""]
        write_text_atomic(path, "\n".join(out))
