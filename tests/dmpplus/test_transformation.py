import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dmpplus.canonical import ExponentialPhase, LinearPhase
from dmpplus.transformation import Gains, Integrator, integrate, target_forcing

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


@given(st.integers(3, 300), st.integers(1, 4), st.integers(0, 2**31))
def test_target_forcing_round_trips_through_the_integrator(n, n_dims, seed):
    """Euler integration driven by the target returns every sample: no discretisation floor."""
    rng = np.random.default_rng(seed)
    dt = 0.01
    y = rng.normal(size=(n, n_dims)).cumsum(axis=0) * 0.01
    goal = y[-1]
    f = target_forcing(y, dt, goal, GAINS)
    f_full = np.vstack([f, f[-1:]])
    y_rep, _, _ = integrate(f_full, dt, 1.0, y[0], (y[1] - y[0]) / dt, goal, GAINS)
    np.testing.assert_allclose(y_rep, y, atol=1e-9 * max(1.0, np.abs(y).max()))


def test_filter_agrees_with_step_by_step_integration():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(500, 3)) * 50
    y0, yd0, goal = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    h, tau = 0.004, 1.7
    y, yd, ydd = integrate(f, h, tau, y0, yd0, goal, GAINS)
    stepper = Integrator(y0, yd0, goal, GAINS, tau)
    ys, yds = [y0], [yd0]
    for k in range(499):
        ys.append(stepper.step(f[k], h))
        yds.append(stepper.yd)
    np.testing.assert_allclose(y, ys, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(yd, yds, rtol=1e-9, atol=1e-9)
    # the accelerations are the ones that produce the velocities
    np.testing.assert_allclose(np.diff(yd, axis=0) / h, ydd[:-1], rtol=1e-7, atol=1e-7)


def test_without_forcing_the_system_converges_to_the_goal():
    goal = np.array([1.0, -2.0])
    y, _, _ = integrate(np.zeros((2000, 2)), 0.005, 1.0, np.zeros(2), np.zeros(2), goal, GAINS)
    np.testing.assert_allclose(y[-1], goal, atol=1e-6)
    # critically damped: no overshoot from rest
    assert np.all(y[:, 0] <= goal[0] + 1e-12)


def test_unstable_step_is_refused():
    with pytest.raises(ValueError, match="time step is too large"):
        integrate(np.zeros((10, 1)), 0.2, 1.0, np.zeros(1), np.zeros(1), np.ones(1), GAINS)
