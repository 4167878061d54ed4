"""join(..., demonstrations=): the junction re-learned against the demonstrations."""

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dmpplus
from dmpplus.relearning import fit_through_integrator, fit_to_demonstration
from dmpplus.surgery import _joined_demonstration


def _curve(seed: int, n: int, duration: float, uneven: bool) -> tuple[np.ndarray, np.ndarray]:
    """A random smooth 2-D curve (a few sines) at ``n`` samples, evenly spaced or not."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    if uneven:
        s = np.sort(np.r_[0.0, rng.uniform(0, 1, n - 2), 1.0])
        s = np.unique(np.round(s, 9))
    freq, amp, phase = rng.uniform(0.5, 3, (3, 2)), rng.normal(size=(3, 2)), rng.uniform(0, 6, 2)
    y = sum(amp[i] * np.sin(np.pi * freq[i] * s[:, None] + phase) for i in range(3))
    return duration * s, 0.05 * y


def _concatenated(first, second, one, two):
    t, y, _ = _joined_demonstration(first, second, one, two)
    return t, y


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 2**31),
    st.integers(40, 160),
    st.integers(40, 160),
    st.integers(5, 30),
    st.booleans(),
)
def test_join_with_demonstrations_is_closer_to_them_than_join_from_models(seed, n1, n2, n, uneven):
    one, two = _curve(seed, n1, 1.0, uneven), _curve(seed + 1, n2, 0.8, uneven)
    first, second = (dmpplus.DMPPlus(n).fit(*d) for d in (one, two))
    t, y = _concatenated(first, second, one, two)
    models_only = dmpplus.mse(y, dmpplus.join(first, second, smoothing=0).rollout(t=t))
    with_demos = dmpplus.join(first, second, demonstrations=(one, two), smoothing=0)
    # without the jerk term the lines are the least-squares optimum over the same kernels, of
    # which the models-only lines are one candidate (the rollout's grid differs by O(step^2))
    assert dmpplus.mse(y, with_demos.rollout(t=t)) <= models_only * (1 + 1e-3) + 1e-14


def test_the_window_gives_the_lines_of_the_full_sums():
    """fit_to_demonstration reads only the samples the free kernels reach: the same lines as
    eq. (10) summed over every sample from the start (the oracle's way)."""
    one, two = _curve(3, 120, 1.0, False), _curve(4, 120, 1.0, False)
    first, second = (dmpplus.DMPPlus(15).fit(*d) for d in (one, two))
    joined = dmpplus.join(first, second)
    free = joined.relearned_kernels_
    t, y, reference = _joined_demonstration(first, second, one, two)
    zeroed = copy.deepcopy(joined)
    zeroed.weights_[free], zeroed.biases_[free] = 0.0, 0.0
    window = fit_to_demonstration(zeroed, free, t, y, reference, smoothing=0.0)
    full = fit_through_integrator(zeroed, free, t, y, quadrature=False, smoothing=0.0)
    for got, want in zip(window, full, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-8 * np.abs(want).max())


@pytest.mark.parametrize("n", [10, 20, 50])
def test_join_of_a_curve_split_in_two_reproduces_the_batch_fit(n):
    t, y = _curve(11, 301, 2.0, False)
    one, two = (t[:151], y[:151]), (t[150:] - t[150], y[150:])
    first, second = (dmpplus.DMPPlus(n).fit(*d) for d in (one, two))
    joined = dmpplus.join(first, second, demonstrations=(one, two))
    np.testing.assert_allclose(_concatenated(first, second, one, two)[1], y, atol=1e-15)
    batch = dmpplus.DMPPlus(joined.n_kernels_).fit(t, y)
    mse_batch = dmpplus.mse(y, batch.rollout())
    mse_models = dmpplus.mse(y, dmpplus.join(first, second).rollout(t=t))
    mse_demos = dmpplus.mse(y, joined.rollout(t=t))
    assert (
        mse_demos <= 1.05 * mse_batch
    )  # measured 0.93 / 0.96 / 0.90 (models only: 1.19 / 1.22 / 1.02)
    assert mse_demos <= mse_models


@pytest.mark.parametrize("n_kernels", [10, 100, 1000])
def test_join_with_demonstrations_relearns_a_constant_number_of_kernels(n_kernels):
    t = np.linspace(0, 20, 4001)
    one, two = (t, np.c_[np.sin(t), np.cos(0.7 * t)]), (t[:2001], np.c_[t[:2001] ** 0.5, t[:2001]])
    first, second = (dmpplus.DMPPlus(n_kernels).fit(*d) for d in (one, two))
    joined = dmpplus.join(first, second, demonstrations=(one, two))
    assert len(joined.relearned_kernels_) == 3
    np.testing.assert_array_equal(
        joined.relearned_kernels_, dmpplus.join(first, second).relearned_kernels_
    )


def test_join_with_demonstrations_leaves_every_other_kernel_as_join_does():
    one, two = _curve(5, 100, 1.0, False), _curve(6, 90, 0.9, False)
    first, second = (dmpplus.DMPPlus(12).fit(*d) for d in (one, two))
    plain = dmpplus.join(first, second)
    demos = dmpplus.join(first, second, demonstrations=(one, two))
    other = np.setdiff1d(np.arange(plain.n_kernels_), plain.relearned_kernels_)
    np.testing.assert_array_equal(demos.weights_[other], plain.weights_[other])
    np.testing.assert_array_equal(demos.centers_, plain.centers_)
    assert demos.goal_ == pytest.approx(plain.goal_) and demos.duration_ == plain.duration_


ONE, TWO = _curve(7, 60, 1.0, False), _curve(8, 50, 0.7, False)
FIRST, SECOND = (dmpplus.DMPPlus(8).fit(*d) for d in (ONE, TWO))


@pytest.mark.parametrize(
    ("demonstrations", "message"),
    [
        (ONE, r"must be \(\(t1, y1\), \(t2, y2\)\)"),
        (5, r"must be \(\(t1, y1\), \(t2, y2\)\)"),
        ((ONE, TWO, TWO), r"must be \(\(t1, y1\), \(t2, y2\)\)"),
        (
            (ONE, (TWO[0], TWO[1][:, 0])),
            r"demonstrations\[1\] has 1 dimensions but the model has 2",
        ),
        ((ONE, (TWO[0][:2], TWO[1][:2])), r"demonstrations\[1\]: .*at least 3"),
        ((ONE, (TWO[0], TWO[1][:-1])), r"demonstrations\[1\]: t and y disagree"),
        (((ONE[0], ONE[1] * np.nan), TWO), r"demonstrations\[0\]: .*finite"),
        (((ONE[0] * 2, ONE[1]), TWO), r"demonstrations\[0\] lasts 2 s but its model .* 1 s"),
    ],
)
def test_join_refuses_bad_demonstrations(demonstrations, message):
    with pytest.raises(ValueError, match=message):
        dmpplus.join(FIRST, SECOND, demonstrations=demonstrations)


def test_orientation_join_refuses_demonstrations():
    t = np.linspace(0, 1, 50)
    q = np.c_[np.cos(t), np.sin(t), 0 * t, 0 * t]
    model = dmpplus.QuaternionDMPPlus(8).fit(t, q)
    with pytest.raises(ValueError, match="position models"):
        dmpplus.join(model, model, demonstrations=((t, q), (t, q)))
