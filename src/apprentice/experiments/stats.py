"""Summary statistics and paired tests for the experiments.

All functions take plain sequences of floats and return dictionaries of Python floats and ints,
so that their results go straight into ``results.json``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats as _stats

__all__ = ["compare_paired", "paired_ratio", "summary", "wilcoxon_paired"]


def _vector(name: str, values: Sequence[float]) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence, got shape {x.shape}")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise ValueError(f"{name} has a non-finite value {x[bad[0]]!r} at index {bad[0]}")
    return x


def _pair(a: Sequence[float], b: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    x, y = _vector("a", a), _vector("b", b)
    if x.shape != y.shape:
        raise ValueError(f"a and b must be paired (same length), got {x.size} and {y.size}")
    return x, y


def summary(values: Sequence[float]) -> dict[str, float]:
    """Median, quartiles and range of a sample.

    Parameters
    ----------
    values : sequence of float, shape (n,)

    Returns
    -------
    dict
        ``n``, ``median``, ``q1``, ``q3`` (25th and 75th percentiles, linear interpolation as
        :func:`numpy.percentile`), ``mean``, ``min``, ``max``.
    """
    x = _vector("values", values)
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return {
        "n": int(x.size),
        "median": float(med),
        "q1": float(q1),
        "q3": float(q3),
        "mean": float(x.mean()),
        "min": float(x.min()),
        "max": float(x.max()),
    }


def wilcoxon_paired(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Two-sided Wilcoxon signed-rank test of the paired differences ``a - b``.

    Parameters
    ----------
    a, b : sequence of float, shape (n,)
        Paired measurements (e.g. the MSE of two methods on the same characters).

    Returns
    -------
    dict
        ``statistic`` (scipy's W), ``p_value``, ``n`` pairs, ``n_nonzero`` pairs that differ,
        ``n_a_less`` pairs where ``a < b``, ``median_difference`` (median of ``a - b``).
        Zero differences are dropped (Wilcoxon's convention). When every pair is equal there is
        nothing to test: ``p_value`` is 1 and ``statistic`` 0.
    """
    x, y = _pair(a, b)
    d = x - y
    nonzero = int(np.count_nonzero(d))
    if nonzero == 0:
        statistic, p_value = 0.0, 1.0
    else:
        res = _stats.wilcoxon(x, y, zero_method="wilcox", alternative="two-sided")
        statistic, p_value = float(res.statistic), float(res.pvalue)
    return {
        "statistic": statistic,
        "p_value": p_value,
        "n": int(d.size),
        "n_nonzero": nonzero,
        "n_a_less": int(np.count_nonzero(d < 0)),
        "median_difference": float(np.median(d)),
    }


def paired_ratio(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Distribution of the per-pair ratio ``a_i / b_i``.

    Parameters
    ----------
    a, b : sequence of float, shape (n,)
        Paired positive measurements (``b`` must be > 0).

    Returns
    -------
    dict
        :func:`summary` of the ratios, plus ``ratio_of_medians`` = median(a) / median(b).
    """
    x, y = _pair(a, b)
    if np.any(y <= 0):
        i = int(np.flatnonzero(y <= 0)[0])
        raise ValueError(f"b must be > 0 to form ratios, got {y[i]!r} at index {i}")
    out = summary(x / y)
    out["ratio_of_medians"] = float(np.median(x) / np.median(y))
    return out


def compare_paired(a: Sequence[float], b: Sequence[float]) -> dict[str, dict[str, float]]:
    """Everything the report says about a paired comparison: both summaries, ratio, test."""
    return {
        "a": summary(a),
        "b": summary(b),
        "ratio": paired_ratio(a, b),
        "wilcoxon": wilcoxon_paired(a, b),
    }
