"""Tests of apprentice.experiments.stats against known values and independent computation."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.experiments import stats


def exact_signed_rank_p(d):
    """Two-sided exact p-value by enumerating all 2^n sign flips (no ties, no zeros)."""
    d = np.asarray(d, float)
    ranks = np.argsort(np.argsort(np.abs(d))) + 1
    t_obs = ranks[d > 0].sum()
    totals = [
        sum(r for r, s in zip(ranks, signs, strict=True) if s)
        for signs in itertools.product([0, 1], repeat=len(d))
    ]
    totals = np.array(totals)
    lower = np.mean(totals <= t_obs)
    upper = np.mean(totals >= t_obs)
    return min(1.0, 2 * min(lower, upper)), min(t_obs, ranks.sum() - t_obs)


def test_summary_known_values():
    s = stats.summary([1, 2, 3, 4, 5, 6, 7, 8, 9])
    assert s == {"n": 9, "median": 5.0, "q1": 3.0, "q3": 7.0, "mean": 5.0, "min": 1.0, "max": 9.0}
    s = stats.summary([4, 1, 3, 2])
    assert s["median"] == 2.5 and s["q1"] == 1.75 and s["q3"] == 3.25


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wilcoxon_matches_exact_enumeration(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=10)
    b = a - rng.normal(0.5, 1.0, size=10)
    p_exact, w_exact = exact_signed_rank_p(a - b)
    res = stats.wilcoxon_paired(a, b)
    assert res["p_value"] == pytest.approx(p_exact, rel=1e-9)
    assert res["statistic"] == pytest.approx(w_exact)
    assert res["n"] == 10 and res["n_nonzero"] == 10
    assert res["n_a_less"] == int(np.sum(a < b))


def test_wilcoxon_known_textbook_value():
    # all 8 differences positive: W = 0, exact two-sided p = 2 / 2^8
    a = np.arange(1, 9, dtype=float) + 10
    b = np.full(8, 10.0)
    res = stats.wilcoxon_paired(a, b)
    assert res["statistic"] == 0
    assert res["p_value"] == pytest.approx(2 / 256)
    assert res["median_difference"] == 4.5


def test_wilcoxon_identical_samples_is_not_significant():
    res = stats.wilcoxon_paired([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert res["p_value"] == 1.0 and res["n_nonzero"] == 0


def test_paired_ratio():
    r = stats.paired_ratio([2.0, 6.0, 1.0], [1.0, 2.0, 4.0])
    assert r["median"] == 2.0
    assert r["ratio_of_medians"] == pytest.approx(2.0 / 2.0)
    with pytest.raises(ValueError, match=r"b must be > 0.*index 1"):
        stats.paired_ratio([1.0, 1.0], [1.0, 0.0])


@pytest.mark.parametrize(
    ("a", "b", "match"),
    [([], [], "non-empty"), ([1.0, np.nan], [1.0, 2.0], "index 1"), ([1.0, 2.0], [1.0], "paired")],
)
def test_bad_input(a, b, match):
    with pytest.raises(ValueError, match=match):
        stats.wilcoxon_paired(a, b)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.01, 100), min_size=1, max_size=40))
def test_summary_is_ordered_and_matches_numpy(xs):
    s = stats.summary(xs)
    assert s["min"] <= s["q1"] <= s["median"] <= s["q3"] <= s["max"]
    assert s["median"] == pytest.approx(np.median(xs))


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=5, max_size=30), st.floats(0.1, 5))
def test_wilcoxon_is_antisymmetric(xs, shift):
    a = np.array(xs)
    b = a + shift * np.linspace(0.5, 1.5, len(a))
    ab, ba = stats.wilcoxon_paired(a, b), stats.wilcoxon_paired(b, a)
    assert ab["p_value"] == pytest.approx(ba["p_value"])
    assert ab["n_a_less"] == ba["n"] - ba["n_a_less"]
