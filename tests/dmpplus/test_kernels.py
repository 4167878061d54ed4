import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dmpplus.kernels import (
    EPSILON,
    LONG_RUN,
    TRUNCATION_SLACK,
    Kernels,
    exponential_layout,
    fit_local_lines,
    forcing,
    linear_layout,
    support_pairs,
)


def dense_activations(x, k: Kernels) -> np.ndarray:
    """Eq. (3) computed directly, shape (n, N): the independent reference.

    The support is tested as ``c - theta <= x <= c + theta`` with the code's slack on theta.
    """
    d = x[:, None] - k.centers[None, :]
    psi = np.exp(-0.5 * k.widths * d**2)
    theta = k.radii * (1 + TRUNCATION_SLACK)
    inside = (x[:, None] >= k.centers - theta) & (x[:, None] <= k.centers + theta)
    return np.where(inside, psi, 0.0)


def test_linear_layout_is_eq_8():
    k = linear_layout(5, p=2.0, q=3.0)
    np.testing.assert_allclose(k.centers, [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(k.widths, (2.0 * 4) ** 2)
    np.testing.assert_allclose(k.radii, 3.0 / 8.0)


@given(st.integers(3, 60), st.floats(0.5, 6.0), st.floats(1.0, 3.0))
def test_exponential_layout_has_the_linear_supports_in_time(n, alpha, p):
    """Eq. (8'): each kernel switches on and off when its linear counterpart does."""
    q = p + 1.0
    k = exponential_layout(n, p=p, q=q, alpha_x=alpha)
    lin = linear_layout(n, p=p, q=q)
    time = lambda x: -np.log(x) / alpha  # noqa: E731 -- the phase's inverse, T = 1
    on, off = time(k.centers + k.radii), time(k.centers - k.radii)
    times = lin.centers  # the linear layout spaces its kernels by (i-1)/(N-1) in time too
    np.testing.assert_allclose(on, times - lin.radii, atol=1e-9)
    np.testing.assert_allclose(off, times + lin.radii, atol=1e-9)
    np.testing.assert_allclose(k.radii * np.sqrt(k.widths), q)  # q standard deviations


def test_truncation_switches_kernels_off_beyond_theta():
    k = linear_layout(3, p=2.0, q=3.0)  # centres 0, .5, 1; h = 16; theta = 0.75
    np.testing.assert_allclose(k.radii, 0.75)
    x = np.array([0.5 - 0.75, 0.5 - 0.7501, -0.75, -0.7501])
    psi = dense_activations(x, k)
    assert psi[0, 1] == pytest.approx(math.exp(-0.5 * 16 * 0.75**2))
    assert psi[1, 1] == 0.0
    assert psi[2, 0] > 0 and psi[3, 0] == 0.0
    np.testing.assert_array_equal(forcing(x[3:], k, np.ones((3, 1)), np.ones((3, 1))), 0.0)


@st.composite
def kernel_sets(draw):
    n = draw(st.integers(2, 30))
    centers = np.sort(draw(st.lists(st.floats(-0.2, 1.2), min_size=n, max_size=n)))
    radii = np.array(draw(st.lists(st.floats(1e-3, 0.5), min_size=n, max_size=n)))
    widths = (3.0 / radii) ** 2
    return Kernels(np.asarray(centers), widths, radii)


@given(kernel_sets(), st.integers(3, 300))
def test_support_pairs_match_dense_activations(k, n):
    x = np.linspace(1.0, -0.1, n)
    samples, index, psi = support_pairs(x, k)
    sparse = np.zeros((n, len(k)))
    np.add.at(sparse, (samples, index), psi)
    np.testing.assert_allclose(sparse, dense_activations(x, k), rtol=1e-12, atol=1e-300)
    # no pair appears twice
    assert len(set(zip(samples.tolist(), index.tolist(), strict=True))) == samples.size


@pytest.mark.parametrize("n_kernels", [2, 10, 1000])
def test_each_sample_touches_few_kernels(n_kernels):
    x = np.linspace(1.0, 0.0, 5000)
    samples, _, _ = support_pairs(x, linear_layout(n_kernels, 2.0, 3.0))
    assert np.bincount(samples).max() <= math.ceil(2 * 3.0 / 2.0) + 1


@given(kernel_sets(), st.integers(3, 100), st.integers(1, 3), st.integers(0, 2**31))
def test_forcing_is_eq_2(k, n, n_dims, seed):
    rng = np.random.default_rng(seed)
    x = np.linspace(1.1, -0.1, n)
    w, b = rng.normal(size=(len(k), n_dims)), rng.normal(size=(len(k), n_dims))
    psi = dense_activations(x, k)
    expected = (psi[:, :, None] * (w[None] * x[:, None, None] + b[None])).sum(1)
    expected /= psi.sum(1)[:, None] + EPSILON
    np.testing.assert_allclose(forcing(x, k, w, b), expected, rtol=1e-9, atol=1e-12)


@given(st.integers(2, 40), st.integers(0, 2**31))
def test_local_lines_are_weighted_least_squares(n_kernels, seed):
    rng = np.random.default_rng(seed)
    x = np.linspace(1.0, 0.0, 400)
    f = rng.normal(size=(400, 2)).cumsum(axis=0)
    k = linear_layout(n_kernels, 2.0, 3.0)
    w, b = fit_local_lines(x, f, k)
    psi = dense_activations(x, k)
    for i in range(n_kernels):
        sw = np.sqrt(psi[:, i])
        design = np.c_[x, np.ones_like(x)] * sw[:, None]
        ref, *_ = np.linalg.lstsq(design, f * sw[:, None], rcond=None)
        np.testing.assert_allclose(w[i], ref[0], rtol=1e-6, atol=1e-6 * np.abs(ref).max())
        np.testing.assert_allclose(b[i], ref[1], rtol=1e-6, atol=1e-6 * np.abs(ref).max())


def test_local_lines_recover_a_line_exactly():
    x = np.linspace(1.0, 0.0, 101)
    f = (3.0 * x - 2.0)[:, None]
    w, b = fit_local_lines(x, f, linear_layout(7, 2.0, 3.0))
    np.testing.assert_allclose(w, 3.0, rtol=1e-7)
    np.testing.assert_allclose(b, -2.0, rtol=1e-7)


def test_kernel_without_samples_gets_zero_line():
    x = np.linspace(1.0, 0.6, 50)
    k = Kernels(np.array([0.0, 0.8]), np.full(2, 400.0), np.full(2, 0.15))
    w, b = fit_local_lines(x, np.ones((50, 1)), k)
    assert w[0, 0] == 0.0 and b[0, 0] == 0.0
    assert b[1, 0] == pytest.approx(1.0)


@given(kernel_sets(), st.integers(0, 2**31))
def test_long_runs_and_pairs_give_the_same_forcing(k, seed):
    """forcing() sums run by run for long runs of samples per kernel: same numbers as pairs."""
    rng = np.random.default_rng(seed)
    n = LONG_RUN * len(k) + 7
    x = np.linspace(1.1, -0.1, n)
    w, b = rng.normal(size=(len(k), 2)), rng.normal(size=(len(k), 2))
    psi = dense_activations(x, k)
    expected = (psi[:, :, None] * (w[None] * x[:, None, None] + b[None])).sum(1)
    expected /= psi.sum(1)[:, None] + EPSILON
    np.testing.assert_allclose(forcing(x, k, w, b), expected, rtol=1e-9, atol=1e-12)
