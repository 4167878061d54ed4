"""The mathematics of eq. (10) by quadrature: Gramian, interpolation, runs, agreement."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson

import dmpplus
from dmpplus import relearning
from dmpplus.relearning import fit_through_integrator
from dmpplus.transformation import Gains, discretise, integrate, uniform_runs

GAINS = Gains(25.0, 6.25)


@settings(max_examples=30, deadline=None)
@given(
    e=st.floats(-2, 2),
    u=st.floats(-20, 20),
    horizon=st.floats(0.01, 3.0),
)
def test_gramian_is_the_integral_of_the_squared_free_response(e, u, horizon):
    """Eq. (10'): z^T L L^T z = int_0^S (C exp(A s) z)^2 ds, the integral summed here."""
    root = relearning._gramian_root(GAINS, horizon)
    z = np.array([e, u])
    s = np.linspace(0.0, horizon, 4001)
    flow = discretise(s[1:], GAINS)[0]  # exp(A s), by the block exponential of eq. (1a)
    position = np.r_[z[0], (flow @ z)[:, 0]]
    integral = simpson(position**2, x=s)
    assert float(z @ root @ root.T @ z) == pytest.approx(integral, rel=1e-5, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    coefficients=st.lists(st.floats(-5, 5), min_size=4, max_size=4),
    seed=st.integers(0, 2**32 - 1),
)
def test_lagrange_reads_a_cubic_exactly(coefficients, seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 1.0, 12)) + np.arange(12) * 0.05  # strictly increasing
    c = np.array(coefficients)
    y = np.polynomial.polynomial.polyval(t, c)[:, None]
    at = rng.uniform(t[0], t[-1], 9)
    value, slope = relearning._lagrange(t, y, at)
    scale = np.abs(c).sum() * 10
    np.testing.assert_allclose(
        value[:, 0], np.polynomial.polynomial.polyval(at, c), atol=1e-9 * scale
    )
    derivative = np.polynomial.polynomial.polyder(c)
    np.testing.assert_allclose(
        slope[:, 0], np.polynomial.polynomial.polyval(at, derivative), atol=1e-8 * scale
    )


def test_grid_of_uniform_runs_integrates_as_step_by_step():
    """Runs of equal steps as filters give what (1a) gives one step at a time."""
    t = np.concatenate(
        [np.linspace(0, 1, 41), np.linspace(1, 1.2, 101)[1:], 1.2 + 0.03 * np.arange(1, 30)]
    )
    assert len(uniform_runs(t)) == 3
    rng = np.random.default_rng(0)
    f = np.cumsum(rng.normal(size=(t.shape[0], 2)), axis=0)
    y0, yd0, goal = np.array([0.1, -0.2]), np.array([1.0, 0.5]), np.array([0.3, 0.4])
    y, yd, _ = integrate(t, f, 1.0, y0, yd0, goal, GAINS)
    phi, g0, g1 = discretise(np.diff(t), GAINS)
    z = np.array([y0 - goal, yd0])
    expected = [z]
    for k in range(t.shape[0] - 1):
        z = phi[k] @ z + np.outer(g0[k], f[k]) + np.outer(g1[k], f[k + 1])
        expected.append(z)
    expected_z = np.array(expected)
    np.testing.assert_allclose(y, expected_z[:, 0] + goal, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(yd, expected_z[:, 1], rtol=1e-10, atol=1e-9)


def _curve(t, c):
    """A smooth 2-D curve: sums of sines with coefficients ``c`` (2, 3, 2)."""
    k = np.arange(1, 4)
    return np.einsum("tk,kd->td", np.sin(1.3 * np.outer(t, k)), c[0]) + np.einsum(
        "tk,kd->td", np.cos(0.9 * np.outer(t, k)), c[1]
    )


def _joined(seed, n_kernels=20):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0, 801)
    c = rng.normal(size=(2, 2, 3, 2))
    first = dmpplus.DMPPlus(n_kernels).fit(t, _curve(t, c[0]))
    second = dmpplus.DMPPlus(n_kernels).fit(t, _curve(t, c[1]))
    return first, second, dmpplus.join(first, second)


def _target(first, second, n_samples):
    """The two rollouts end to end, sampled ``n_samples`` times over the joined 8 s."""
    t = np.linspace(0.0, first.duration_ + second.duration_, n_samples)
    t1, t2 = t[t <= first.duration_], t[t >= first.duration_] - first.duration_
    tail = second.rollout(t=t2) - second.y0_ + first.goal_
    if t2[0] == 0.0:
        tail = tail[1:]
    return t, np.vstack([first.rollout(t=t1), tail])


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_quadrature_agrees_with_the_sums_at_the_samples(seed):
    """Without the jerk term both ways take the same least squares: the integral of the
    squared error and its sum over dense samples have the same minimiser."""
    first, second, joined = _joined(seed)
    free = joined.relearned_kernels_
    t, y = _target(first, second, 8001)
    at_samples = fit_through_integrator(joined, free, t, y, quadrature=False, smoothing=0.0)
    by_quadrature = fit_through_integrator(joined, free, t, y, quadrature=True, smoothing=0.0)
    for direct, quadrature in zip(at_samples, by_quadrature, strict=True):
        np.testing.assert_allclose(quadrature, direct, atol=1e-2 * np.abs(direct).max())


def test_quadrature_does_not_depend_on_the_sample_rate():
    """The same curve at 1,601 and at 16,001 samples gives the same lines."""
    first, second, joined = _joined(7)
    free = joined.relearned_kernels_
    coarse = fit_through_integrator(joined, free, *_target(first, second, 1601), quadrature=True)
    fine = fit_through_integrator(joined, free, *_target(first, second, 16001), quadrature=True)
    for a, b in zip(coarse, fine, strict=True):
        np.testing.assert_allclose(a, b, atol=2e-3 * np.abs(b).max())


def test_quadrature_on_the_models_own_curve_gives_its_lines_back():
    joined = _joined(3)[2]
    free = joined.relearned_kernels_
    t = np.linspace(0.0, joined.duration_, 16001)
    w, b = fit_through_integrator(joined, free, t, joined.rollout(t=t), True, smoothing=0.0)
    np.testing.assert_allclose(w, joined.weights_[free], atol=3e-3 * np.abs(w).max())
    np.testing.assert_allclose(b, joined.biases_[free], atol=3e-3 * np.abs(b).max())


def test_quadrature_grid_does_not_grow_with_the_samples():
    first, second, joined = _joined(1)
    free = joined.relearned_kernels_
    sizes = {
        n: relearning._support_grid(joined, free, _target(first, second, n)[0]).shape[0]
        for n in (1601, 16001)
    }
    assert sizes[1601] == sizes[16001] < 1601


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_kernels=st.sampled_from([6, 15, 30]))
def test_full_fit_by_quadrature_agrees_with_the_sums(seed, n_kernels):
    """The orientation models' fit re-learns every kernel (eq. 10, all free): over dense
    samples the quadrature, whose cost does not depend on them, takes the same least squares
    as the sums at the samples."""
    t = np.linspace(0.0, 4.0, 16001)
    y = _curve(t, np.random.default_rng(seed).normal(size=(2, 3, 2)))
    model = dmpplus.DMPPlus(n_kernels).fit(t, y)
    free = np.arange(n_kernels)
    assert relearning.prefers_quadrature(model, free, t)  # what the fit takes by default
    at_samples = fit_through_integrator(model, free, t, y, quadrature=False, smoothing=0.0)
    by_quadrature = fit_through_integrator(model, free, t, y, quadrature=True, smoothing=0.0)
    for direct, quadrature in zip(at_samples, by_quadrature, strict=True):
        np.testing.assert_allclose(quadrature, direct, atol=1e-2 * np.abs(direct).max())
