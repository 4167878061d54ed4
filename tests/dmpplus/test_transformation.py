import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dmpplus.canonical import ExponentialPhase, LinearPhase
from dmpplus.transformation import Gains, Integrator, integrate, refine, target_forcing

GAINS = Gains(25.0, 25.0 / 4)


def test_linear_phase_runs_from_one_to_zero_and_beyond():
    phase = LinearPhase(period=2.0)
    np.testing.assert_allclose(
        phase.analytical_solution(np.array([0.0, 1.0, 2.0, 3.0])), [1.0, 0.5, 0.0, -0.5]
    )
    np.testing.assert_allclose(phase.analytical_solution(np.array([4.0]), tau=2.0), [0.0])
    np.testing.assert_allclose(phase.differential_equation(np.array([0.3])), [-0.5])


def test_exponential_phase_solves_its_equation():
    phase = ExponentialPhase(period=1.5, alpha_x=4.0)
    t = np.linspace(0, 1.5, 3001)
    x = phase.analytical_solution(t)
    assert x[-1] == pytest.approx(np.exp(-4.0))
    np.testing.assert_allclose(
        np.gradient(x, t)[1:-1], phase.differential_equation(x)[1:-1], rtol=1e-5
    )


def _foh_solution(t, f, y0, yd0, goal, tau=1.0):
    """Eq. (1) under the piecewise-linear forcing through ``f`` at ``t``, by solve_ivp."""
    k, d = GAINS.alpha_z * GAINS.beta_z, GAINS.alpha_z

    def rhs(time, z):
        n = z.size // 2
        force = np.array([np.interp(time, t, f[:, j]) for j in range(n)])
        e, u = z[:n], z[n:]
        return np.r_[u / tau, (-k * e - d * u + force) / tau]

    z0 = np.r_[y0 - goal, tau * yd0]
    sol = solve_ivp(
        rhs,
        (t[0], t[-1]),
        z0,
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
        method="DOP853",
        max_step=float(np.diff(t).min()),
    )
    n = y0.size
    return sol.y[:n].T + goal, sol.y[n:].T / tau


@settings(max_examples=12, deadline=None)
@given(
    st.integers(3, 25),
    st.integers(1, 3),
    st.floats(0.3, 3.0),
    st.floats(0.001, 0.2),
    st.booleans(),
    st.integers(0, 2**31),
)
def test_exact_discretisation_matches_a_fine_ode_solve(n, n_dims, tau, h, uneven, seed):
    """Eq. (1a) is the exact flow under a forcing held linear between samples, at any step."""
    rng = np.random.default_rng(seed)
    steps = h * (rng.uniform(0.5, 1.5, n - 1) if uneven else np.ones(n - 1))
    t = np.r_[0.0, np.cumsum(steps)]
    f = rng.normal(size=(n, n_dims)) * 100
    y0, yd0, goal = rng.normal(size=(3, n_dims))
    y, yd, ydd = integrate(t, f, tau, y0, yd0, goal, GAINS)
    y_ref, yd_ref = _foh_solution(t, f, y0, yd0, goal, tau)
    np.testing.assert_allclose(y, y_ref, atol=1e-7 * max(1.0, np.abs(y_ref).max()))
    np.testing.assert_allclose(yd, yd_ref, atol=1e-6 * max(1.0, np.abs(yd_ref).max()))
    # the accelerations are eq. (1) at the samples
    expected = (GAINS.alpha_z * (GAINS.beta_z * (goal - y) - tau * yd) + f) / tau**2
    np.testing.assert_allclose(ydd, expected, rtol=1e-12, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.integers(3, 60), st.integers(2, 7), st.integers(0, 2**31))
def test_cutting_steps_into_substeps_changes_nothing_for_a_linear_hold(n, m, seed):
    """Step invariance: the same piecewise-linear forcing on a grid m times finer, same curve."""
    rng = np.random.default_rng(seed)
    t = np.r_[0.0, np.cumsum(rng.uniform(0.005, 0.05, n - 1))]
    f = rng.normal(size=(n, 2)) * 50
    y0, yd0, goal = rng.normal(size=(3, 2))
    coarse, _, _ = integrate(t, f, 1.0, y0, yd0, goal, GAINS)
    fine_t = refine(t, m)
    fine_f = np.c_[np.interp(fine_t, t, f[:, 0]), np.interp(fine_t, t, f[:, 1])]
    fine, _, _ = integrate(fine_t, fine_f, 1.0, y0, yd0, goal, GAINS)
    np.testing.assert_allclose(fine[::m], coarse, atol=1e-9 * max(1.0, np.abs(coarse).max()))


@settings(max_examples=10, deadline=None)
@given(st.integers(5, 60), st.integers(1, 3), st.integers(0, 2**31))
@example(8, 2, 507321547)  # the case that broke a fixed tolerance of 5e-3 of the extent
def test_the_continuous_target_returns_the_spline_through_the_samples(n, n_dims, seed):
    """Eq. (1b): driven by its target, eq. (1) follows the demonstration's spline.

    The forcing is held linear between the grid's points, so the rollout meets the samples up
    to an error of second order in the grid's step: halving the step quarters it.
    """
    rng = np.random.default_rng(seed)
    t = np.r_[0.0, np.cumsum(rng.uniform(0.008, 0.012, n - 1))]  # 100 Hz with jitter
    y = rng.normal(size=(n, n_dims)).cumsum(axis=0) * 0.01

    def error(m: int) -> float:
        fine = refine(t, m)
        f, yd0 = target_forcing(t, y, y[-1], GAINS, at=fine)
        y_rep, _, _ = integrate(fine, f, 1.0, y[0], yd0, y[-1], GAINS)
        return float(np.abs(y_rep[::m] - y).max())

    coarse, fine = error(8), error(16)
    assert coarse <= 1e-2 * np.ptp(y)
    assert fine <= 0.3 * coarse + 1e-12 * np.ptp(y)


def test_the_filter_and_the_step_loop_agree():
    """The uniform grid's filter (1a) and the uneven grid's loop are the same recurrence."""
    rng = np.random.default_rng(0)
    f = rng.normal(size=(500, 3)) * 50
    y0, yd0, goal = rng.normal(size=(3, 3))
    t = np.arange(500) * 0.004
    y, yd, _ = integrate(t, f, 1.7, y0, yd0, goal, GAINS)
    t_uneven = t.copy()
    t_uneven[1:-1] += 1e-7 * np.sin(np.arange(1, 499))  # uneven: the loop
    y2, _, _ = integrate(t_uneven, f, 1.7, y0, yd0, goal, GAINS)
    np.testing.assert_allclose(y, y2, atol=1e-5)
    stepper = Integrator(y0, yd0, goal, GAINS, 1.7, f0=f[0])
    ys, yds = [y0], [yd0]
    for k in range(1, 500):
        ys.append(stepper.step(f[k], 0.004))
        yds.append(stepper.yd)
    np.testing.assert_allclose(y, ys, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(yd, yds, rtol=1e-9, atol=1e-9)


def test_without_forcing_the_system_converges_to_the_goal():
    goal = np.array([1.0, -2.0])
    t = np.arange(2000) * 0.005
    y, _, _ = integrate(t, np.zeros((2000, 2)), 1.0, np.zeros(2), np.zeros(2), goal, GAINS)
    np.testing.assert_allclose(y[-1], goal, atol=1e-6)
    # critically damped: no overshoot from rest
    assert np.all(y[:, 0] <= goal[0] + 1e-12)


def test_no_step_is_too_large():
    """The exact flow is stable at any step (Euler was not beyond about 2 / alpha_z)."""
    goal = np.ones(1)
    t = np.arange(10) * 0.5
    y, _, _ = integrate(t, np.zeros((10, 1)), 1.0, np.zeros(1), np.zeros(1), goal, GAINS)
    fine_t = np.arange(0, 4.5 + 1e-9, 0.001)
    y_fine, _, _ = integrate(
        fine_t, np.zeros((fine_t.size, 1)), 1.0, np.zeros(1), np.zeros(1), goal, GAINS
    )
    np.testing.assert_allclose(y, y_fine[::500], atol=1e-12)
