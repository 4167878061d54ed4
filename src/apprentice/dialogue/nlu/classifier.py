"""The statistical fallback of the NLU: a multinomial naive Bayes intent classifier.

It is used only for utterances the grammar does not match, and only when enough of the
utterance is known to it (``min_known``). Its features are those of the delexicalised tokens
(slot values already replaced by ``<slot>``): word unigrams and bigrams with sentence boundaries,
and character trigrams inside words (so that an unseen inflection or a typo the spelling
corrector left alone still shares evidence with known words). It is trained on the utterances the
grammar generates plus hand-written variants (:mod:`apprentice.dialogue.nlu.corpus`).

.. math::

    \\log P(c \\mid x) \\propto \\log P(c) + \\frac{T}{|x|} \\sum_f x_f \\log \\frac{n_{cf}
    + \\alpha}{\\sum_g n_{cg} + \\alpha |V|}

The likelihood is averaged over the :math:`|x|` known features and scaled by a temperature T: naive
Bayes multiplies correlated evidence (a word, its bigrams, its character trigrams) as if it were
independent, and without the averaging its posteriors are near 0 or 1 whatever the input.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import numpy as np

__all__ = ["NaiveBayesIntentClassifier", "features"]


def features(tokens: Sequence[str]) -> list[str]:
    """The feature strings of one delexicalised utterance."""
    words = ["<s>", *tokens, "</s>"]
    feats = list(tokens)
    feats += [f"{a}_{b}" for a, b in pairwise(words)]
    for w in tokens:
        if not w.startswith("<") and len(w) > 3:
            padded = f"#{w}#"
            feats += [f"c:{padded[i : i + 3]}" for i in range(len(padded) - 2)]
    return feats


class NaiveBayesIntentClassifier:
    """Multinomial naive Bayes over :func:`features`.

    Parameters
    ----------
    alpha : float
        Additive (Laplace/Lidstone) smoothing, > 0.
    temperature : float
        T in the formula above, > 0.
    min_known : float
        Fraction of the utterance's words (outside slot placeholders) that must have been seen in
        training; below it :meth:`predict` abstains (returns probability 0).

    Attributes
    ----------
    classes_ : list of str, shape (n_classes,)
        The intents seen in training.
    vocabulary_ : dict
        Feature string -> column.
    log_prior_ : array, shape (n_classes,)
    log_likelihood_ : array, shape (n_classes, n_features)
    """

    def __init__(self, alpha: float = 0.1, temperature: float = 2.0, min_known: float = 0.5):
        self.alpha = alpha
        self.temperature = temperature
        self.min_known = min_known

    def fit(self, utterances: Sequence[Sequence[str]], labels: Sequence[str]):
        """Train on delexicalised token lists and their intents; returns self."""
        for name in ("alpha", "temperature"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not 0 <= self.min_known <= 1:
            raise ValueError(f"min_known must be in [0, 1], got {self.min_known!r}")
        if len(utterances) != len(labels) or not utterances:
            raise ValueError(
                f"need as many labels as utterances (>0), got {len(utterances)} and {len(labels)}"
            )
        self.classes_ = sorted(set(labels))
        index = {c: k for k, c in enumerate(self.classes_)}
        self.vocabulary_: dict[str, int] = {}
        rows, cols = [], []
        for tokens, label in zip(utterances, labels, strict=True):
            for f in features(tokens):
                rows.append(index[label])
                cols.append(self.vocabulary_.setdefault(f, len(self.vocabulary_)))
        counts = np.zeros((len(self.classes_), len(self.vocabulary_)))
        np.add.at(counts, (np.array(rows), np.array(cols)), 1.0)
        smoothed = counts + self.alpha
        self.log_likelihood_ = np.log(smoothed / smoothed.sum(axis=1, keepdims=True))
        prior = np.bincount([index[c] for c in labels], minlength=len(self.classes_))
        self.log_prior_ = np.log(prior / prior.sum())
        return self

    def predict_proba(self, tokens: Sequence[str]) -> dict[str, float]:
        """Posterior probability of each intent for one delexicalised utterance.

        Features never seen in training are ignored; an utterance with none known gets the prior.
        """
        if not hasattr(self, "classes_"):
            raise RuntimeError("NaiveBayesIntentClassifier is not fitted; call fit() first")
        cols = [self.vocabulary_[f] for f in features(tokens) if f in self.vocabulary_]
        evidence = self.log_likelihood_[:, cols].mean(axis=1) if cols else 0.0
        scores = self.log_prior_ + self.temperature * evidence
        p = np.exp(scores - scores.max())
        p /= p.sum()
        return dict(zip(self.classes_, p.tolist(), strict=True))

    def known_fraction(self, tokens: Sequence[str]) -> float:
        """Fraction of the words of ``tokens`` (placeholders aside) seen in training."""
        words = [w for w in tokens if not w.startswith("<")]
        if not words:
            return 1.0
        return sum(w in self.vocabulary_ for w in words) / len(words)

    def predict(self, tokens: Sequence[str]) -> tuple[str, float]:
        """The most probable intent and its posterior; probability 0 when abstaining (fewer
        than ``min_known`` of the words known)."""
        proba = self.predict_proba(tokens)
        best = max(proba, key=proba.__getitem__)
        if self.known_fraction(tokens) < self.min_known:
            return best, 0.0
        return best, proba[best]
