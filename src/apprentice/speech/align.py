"""Word alignment by edit distance, and the word error rate built on it."""

from __future__ import annotations

from collections.abc import Sequence

#: One column of an alignment: (hypothesis word or None, reference word or None).
Column = tuple[str | None, str | None]


def align(hyp: Sequence[str], ref: Sequence[str]) -> list[Column]:
    """Levenshtein alignment of a hypothesis to a reference.

    Substitutions, insertions and deletions cost 1; among equally cheap alignments a substitution
    is preferred to an insertion plus a deletion.

    Returns
    -------
    list of (str or None, str or None)
        Columns in order; ``(h, None)`` is an inserted hypothesis word, ``(None, r)`` a deleted
        reference word.
    """
    n, m = len(hyp), len(ref)
    d = [[0] * (m + 1) for _ in range(n + 1)]
    for i in range(n + 1):
        d[i][0] = i
    for j in range(m + 1):
        d[0][j] = j
    for i in range(1, n + 1):
        hi = hyp[i - 1]
        row, prev = d[i], d[i - 1]
        for j in range(1, m + 1):
            sub = prev[j - 1] + (hi != ref[j - 1])
            row[j] = min(sub, prev[j] + 1, row[j - 1] + 1)
    cols: list[Column] = []
    i, j = n, m
    while i or j:
        if i and j and d[i][j] == d[i - 1][j - 1] + (hyp[i - 1] != ref[j - 1]):
            cols.append((hyp[i - 1], ref[j - 1]))
            i, j = i - 1, j - 1
        elif i and d[i][j] == d[i - 1][j] + 1:
            cols.append((hyp[i - 1], None))
            i -= 1
        else:
            cols.append((None, ref[j - 1]))
            j -= 1
    cols.reverse()
    return cols


def word_errors(hyp: Sequence[str], ref: Sequence[str]) -> int:
    """Number of substitutions, insertions and deletions between ``hyp`` and ``ref``."""
    return sum(h != r for h, r in align(hyp, ref))


def word_error_rate(pairs: Sequence[tuple[Sequence[str], Sequence[str]]]) -> float:
    """Corpus WER: total word errors over total reference words of (hyp, ref) pairs."""
    n_ref = sum(len(r) for _, r in pairs)
    if n_ref == 0:
        raise ValueError("word_error_rate needs at least one reference word")
    return sum(word_errors(h, r) for h, r in pairs) / n_ref
