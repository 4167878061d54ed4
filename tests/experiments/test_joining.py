"""Tests of the joining experiment (Fig. 3)."""

import copy

import numpy as np
import pytest

import dmpplus
from apprentice.experiments import joining, uji


def test_concatenate_starts_the_second_at_the_first_end():
    t1, y1 = np.arange(4) * 0.1, np.column_stack([np.arange(4.0), np.zeros(4)])
    t2, y2 = 5 + np.arange(3) * 0.1, np.array([[10.0, 10.0], [11.0, 12.0], [12.0, 14.0]])
    t, y = joining.concatenate(t1, y1, t2, y2)
    np.testing.assert_allclose(t, np.arange(6) * 0.1)
    np.testing.assert_allclose(y, [[0, 0], [1, 0], [2, 0], [3, 0], [4, 2], [5, 4]])


def test_random_pairs_are_distinct_and_never_self():
    pairs = joining.random_pairs(30, 200, seed=1)
    assert pairs.shape == (200, 2)
    assert np.all(pairs[:, 0] != pairs[:, 1])
    assert len({tuple(p) for p in pairs}) == 200
    np.testing.assert_array_equal(pairs, joining.random_pairs(30, 200, seed=1))
    assert len(joining.random_pairs(3, 100)) == 6  # only 3 * 2 ordered pairs exist
    with pytest.raises(ValueError, match="at least 2"):
        joining.random_pairs(1, 5)


def test_junction_roughness_of_a_parabola():
    dt = 0.01
    t = np.arange(100) * dt
    y = np.column_stack([3.0 * t**2, t])  # acceleration 6 everywhere, no change
    r = joining.junction_roughness(y, dt, 50)
    assert r["peak_acc"] == pytest.approx(6.0)
    assert r["peak_jump"] == pytest.approx(0.0, abs=1e-6)
    kinked = np.column_stack([np.abs(t - t[50]), t])  # velocity jumps at 50
    assert joining.junction_roughness(kinked, dt, 50)["peak_jump"] > 10


def test_pick_pair_prefers_one_writer(demos):
    a, b = joining.pick_pair(uji.single_stroke_demos())
    assert (a.label, b.label) == ("a", "b")
    assert a.key[:-1] == b.key[:-1]
    with pytest.raises(ValueError, match="no single-stroke"):
        joining.pick_pair(demos, "a", "%")


def test_join_pair_is_comparable_to_batch(demos):
    r = joining.join_pair(demos[0], demos[1], n_kernels=10)
    assert r["y_join"].shape == r["y"].shape == r["y_batch"].shape
    assert r["n_kernels"] == 19
    assert r["mse_join"] < 10 * r["mse_batch"] + 1e-9


def test_joining_section(demos, tmp_path):
    a_and_b = list(joining.pick_pair(uji.single_stroke_demos()))
    sec = joining.joining_section(a_and_b + list(demos), tmp_path, n_pairs=6)
    assert sec.numbers["n_pairs"] + sec.numbers["n_failed"] == 6
    assert (tmp_path / "fig3_join.png").exists()
    assert ("**supported**" in sec.verdict) == sec.numbers["supported"]


def test_laid_out_batch_on_the_even_layout_is_the_ordinary_fit(demos):
    d = demos[2]
    plain = dmpplus.DMPPlus(12).fit(d.t, d.y)
    laid_out = joining.LaidOutDMPPlus(plain.kernels_).fit(d.t, d.y)
    np.testing.assert_allclose(laid_out.weights_, plain.weights_, rtol=1e-12, atol=0)
    np.testing.assert_allclose(laid_out.rollout(), plain.rollout(), rtol=0, atol=1e-15)


@pytest.mark.parametrize("n", [10, 20])
def test_no_line_of_the_relearned_kernels_beats_the_floor(demos, n):
    first, second = demos[0], demos[3]
    joined = dmpplus.join(*(dmpplus.DMPPlus(n).fit(d.t, d.y) for d in (first, second)))
    t, y = joining.concatenate(first.t, first.y, second.t, second.y)
    t = t - t[0]
    y_join = joined.rollout(t=t)
    floor = joining.join_floor(joined, t, y, y_join)
    oracle = dmpplus.mse(y, joining.join_oracle(joined, t, y))
    assert 0 < floor <= oracle <= dmpplus.mse(y, y_join)
    # the floor depends only on what the re-learned kernels cannot reach
    assert joining.join_floor(joined, t, y, joining.join_oracle(joined, t, y)) == pytest.approx(
        floor, rel=1e-6
    )
    rng = np.random.default_rng(n)
    free = joined.relearned_kernels_
    for _ in range(5):
        other = copy.deepcopy(joined)
        other.weights_[free] += rng.normal(0, 1, other.weights_[free].shape)
        other.biases_[free] += rng.normal(0, 1, other.biases_[free].shape)
        assert dmpplus.mse(y, other.rollout(t=t)) >= oracle >= floor
    assert joining.join_floor(joined, t, y_join, y_join) == 0.0
