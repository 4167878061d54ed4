import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

import dmpplus
from dmpplus.kernels import EPSILON

from .conftest import smooth_curve


@pytest.mark.parametrize("decay", ["linear", "exponential"])
def test_dmp_plus_reproduces_a_smooth_curve(curve, decay):
    t, y = curve
    m = dmpplus.DMPPlus(n_kernels=20, decay=decay).fit(t, y)
    assert m.weights_.shape == m.biases_.shape == (20, 2)
    y_hat = m.rollout()
    assert y_hat.shape == y.shape
    assert dmpplus.mse(y, y_hat) < 1e-7
    np.testing.assert_array_equal(y_hat[0], y[0])


@pytest.mark.parametrize("decay", ["linear", "exponential"])
def test_error_keeps_falling_as_kernels_are_added(curve, decay):
    """No floor from the integration scheme: only function approximation is left."""
    t, y = curve
    errors = [
        dmpplus.mse(y, dmpplus.DMPPlus(n, decay=decay).fit(t, y).rollout())
        for n in (5, 10, 20, 50, 100)
    ]
    assert all(b < a for a, b in itertools.pairwise(errors))
    assert errors[-1] < 1e-11


def test_dmp_plus_beats_the_classic_dmp_with_twice_the_kernels(curve):
    t, y = curve
    plus = dmpplus.mse(y, dmpplus.DMPPlus(10).fit(t, y).rollout())
    classic = dmpplus.mse(y, dmpplus.ClassicDMP(20).fit(t, y).rollout())
    assert plus < classic


@pytest.mark.parametrize("decay", ["linear", "exponential"])
def test_after_the_end_the_model_stops_on_its_goal_without_a_jolt(curve, decay):
    """Eq. (2a): a quintic stop, then no forcing at all; the acceleration has no step."""
    t, y = curve  # ends while moving
    m = dmpplus.DMPPlus(10, decay=decay).fit(t, y)
    t_long = np.arange(0, 4.0, m.dt_ / 4)
    sim = m.simulate(t=t_long)
    stop = m.stop(m.y0_, m.goal_)
    x = m._phase(t_long, 1.0)
    gone = t_long > m.duration_ + stop.length + 1e-9
    np.testing.assert_array_equal(m.forcing_term(x[gone], m.y0_, m.goal_), 0.0)
    np.testing.assert_allclose(sim.y[-1], m.goal_, atol=1e-6)
    np.testing.assert_allclose(sim.yd[-1], 0.0, atol=1e-5)
    during = t_long <= m.duration_
    # less than half the overshoot of eq. (1) left to itself, |v| / (e omega)
    speed = np.linalg.norm(sim.yd[during][-1])
    free_overshoot = speed / (np.e * np.sqrt(m.gains.alpha_z * m.gains.beta_z))
    assert np.linalg.norm(sim.y[~during] - m.goal_, axis=1).max() < free_overshoot / 2
    acc = np.linalg.norm(sim.ydd, axis=1)
    gentle = max(acc[during].max(), m.gains.alpha_z * speed)  # see dmpplus.stop
    assert acc[~during].max() <= 3.0 * gentle * (1 + 1e-6)
    # no step: across the end, the acceleration's change per sample halves with the step
    # (a step would not shrink)
    finer = m.simulate(t=np.arange(0, 4.0, m.dt_ / 8)).ydd
    k = int(np.argmax(~during))
    jump = np.abs(np.diff(sim.ydd[k - 2 : k + 2], axis=0)).max()
    jump_finer = np.abs(np.diff(finer[2 * k - 4 : 2 * k + 4], axis=0)).max()
    assert jump_finer < 0.6 * jump


def test_a_model_is_a_curve_in_time(curve):
    """Rollouts on grids 4x finer, 0.85x and uneven sample one curve, to a small fraction of
    the model's own error."""
    t, y = curve
    m = dmpplus.DMPPlus(20).fit(t, y)
    reference = m.rollout(t=t)
    error = np.sqrt(dmpplus.mse(y, reference))
    fine = m.rollout(t=np.linspace(0, 1, 4 * 200 + 1))[::4]
    np.testing.assert_allclose(fine, reference, atol=0.1 * error)
    coarse_t = np.arange(0, 1 + 1e-12, 0.85 * m.dt_)
    spline = CubicSpline(t, reference, axis=0)
    np.testing.assert_allclose(m.rollout(t=coarse_t), spline(coarse_t), atol=0.05 * error)


def test_uneven_timestamps_are_a_curve_too(curve):
    """A recording at 50 Hz with jitter learns the model its even twin learns."""
    t, y = curve
    rng = np.random.default_rng(1)
    t50 = np.arange(51) * 0.02
    jitter = t50 + np.r_[0, rng.uniform(-0.004, 0.004, 49), 0]
    spline = CubicSpline(t, y, axis=0)
    even = dmpplus.DMPPlus(10).fit(t50, spline(t50))
    uneven = dmpplus.DMPPlus(10).fit(jitter, spline(jitter))
    assert (
        dmpplus.mse(spline(jitter), uneven.rollout(t=jitter))
        < 2 * dmpplus.mse(spline(t50), even.rollout(t=t50)) + 1e-12
    )
    np.testing.assert_allclose(uneven.rollout(), even.rollout(), atol=2e-3 * np.ptp(y))


def test_several_demonstrations_of_different_lengths_make_one_model(curve):
    t, y = curve
    demos_t = [t, np.linspace(0, 1.5, 151), np.linspace(0, 0.8, 61)]
    spline = CubicSpline(t, y, axis=0)
    demos_y = [spline(dt / dt[-1]) for dt in demos_t]  # one shape at three speeds
    m = dmpplus.DMPPlus(15).fit(demos_t, demos_y)
    assert m.duration_ == pytest.approx(np.mean([d[-1] for d in demos_t]))
    for dt, dy in zip(demos_t, demos_y, strict=True):
        rep = m.rollout(t=dt, tau=dt[-1] / m.duration_)
        single = dmpplus.DMPPlus(15).fit(dt, dy).rollout(t=dt)
        assert dmpplus.mse(dy, rep) < 5 * dmpplus.mse(dy, single) + 1e-10


def test_exponential_model_forcing_vanishes_too(curve):
    t, y = curve
    for n in (2, 5, 10, 30):
        m = dmpplus.DMPPlus(n, decay="exponential").fit(t, y)
        assert np.all(m.centers_ - m.radii_ > 0)  # the phase passes every truncation
        sim = m.simulate(t=np.arange(0, 5.0, m.dt_))
        np.testing.assert_allclose(sim.y[-1], m.goal_, atol=1e-5)


def test_temporal_scaling_stretches_time_exactly(curve):
    t, y = curve
    m = dmpplus.DMPPlus(15).fit(t, y)
    base = m.simulate()
    slow = m.simulate(tau=2.5)
    np.testing.assert_allclose(slow.t, 2.5 * base.t)
    np.testing.assert_allclose(slow.y, base.y, atol=1e-12)
    np.testing.assert_allclose(slow.yd, base.yd / 2.5, atol=1e-9)
    np.testing.assert_allclose(slow.ydd, base.ydd / 2.5**2, atol=1e-7)


def test_other_time_steps_converge_to_the_same_movement(curve):
    t, y = curve
    m = dmpplus.DMPPlus(15).fit(t, y)
    fine = m.rollout(t=np.linspace(0, 1, 2001))
    assert np.abs(fine[::10] - m.rollout()).max() < 0.02 * np.ptp(y)


def test_dmp_plus_is_translation_invariant(curve):
    t, y = curve
    m = dmpplus.DMPPlus(10).fit(t, y)
    shift = np.array([0.3, -1.2])
    np.testing.assert_allclose(
        m.rollout(y0=m.y0_ + shift, goal=m.goal_ + shift), m.rollout() + shift, atol=1e-12
    )


def test_new_goal_is_reached(curve):
    t, y = curve
    m = dmpplus.DMPPlus(10).fit(t, y)
    goal = m.goal_ + [0.5, 0.2]
    end = m.rollout(t=np.arange(0, 3.0, m.dt_), goal=goal)[-1]
    np.testing.assert_allclose(end, goal, atol=1e-5)


def test_dimensions_are_independent(curve):
    t, y = curve
    joint = dmpplus.DMPPlus(12).fit(t, y).rollout()
    for d in range(2):
        np.testing.assert_allclose(joint[:, d], dmpplus.DMPPlus(12).fit(t, y[:, d]).rollout()[:, 0])


def test_one_dimensional_input_gives_one_column(curve):
    t, y = curve
    assert dmpplus.DMPPlus(5).fit(t, y[:, 0]).rollout().shape == (t.size, 1)


@given(st.integers(30, 200), st.integers(2, 30), st.integers(0, 2**31))
def test_refitting_a_rollout_reproduces_it(n, n_kernels, seed):
    """A model fitted to another model's rollout with the same kernels reproduces it closely."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n)
    y = np.cumsum(rng.normal(size=(n, 2)), axis=0) * 0.01
    first = dmpplus.DMPPlus(n_kernels).fit(t, y).rollout()
    again = dmpplus.DMPPlus(n_kernels).fit(t, first).rollout()
    scale = max(np.ptp(first), 1e-12)
    assert np.sqrt(dmpplus.mse(first, again)) <= 0.25 * scale + 1e-12


def test_forcing_of_a_constant_line_is_that_line_everywhere_covered(curve):
    t, y = curve
    m = dmpplus.DMPPlus(8).fit(t, y)
    m.weights_[:] = 2.0
    m.biases_[:] = -1.0
    x = np.linspace(1, 0, 50)
    f = m.forcing_term(x, m.y0_, m.goal_)
    np.testing.assert_allclose(f, (2 * x - 1)[:, None] * np.ones(2), atol=1e-6 + EPSILON * 1e3)


def test_classic_dmp_moves_continuously_with_its_goal(curve):
    t, y = curve
    c = dmpplus.ClassicDMP(20).fit(t, y)
    extent = np.ptp(y, axis=0)
    for nudge in (1e-3, 1e-1):
        goal = c.goal_ + nudge * extent
        moved = c.rollout(goal=goal)
        # no more than the goal moved, whatever g - y0 was (the fix for g ~ y0)
        assert np.abs(moved - c.rollout()).max() <= 1.01 * nudge * extent.max()
        np.testing.assert_allclose(moved[-1], goal, atol=0.05 * extent.max())


def test_classic_dmp_with_a_start_near_its_goal_is_not_amplified():
    t = np.linspace(0, 1, 201)
    y = np.c_[np.sin(2 * np.pi * t), t]
    y[:, 0] += 1e-5 * t  # g - y0 is 1e-5 of the extent: the original scaling divides by it
    c = dmpplus.ClassicDMP(30).fit(t, y)
    moved = c.rollout(goal=c.goal_ + [1e-3, 0.0])
    assert np.abs(moved - c.rollout()).max() < 1.01e-3


def test_classic_dmp_learns_a_closed_curve_where_g_equals_y0():
    t = np.linspace(0, 1, 201)
    y = np.c_[np.sin(2 * np.pi * t), 1 - np.cos(2 * np.pi * t)]
    y[-1] = y[0]
    c = dmpplus.ClassicDMP(30).fit(t, y)
    np.testing.assert_allclose(c.amplitude_, np.ptp(y, axis=0))
    assert dmpplus.mse(y, c.rollout()) < 1e-2 * np.mean(y**2)


def test_classic_dmp_uses_the_literature_layout(curve):
    t, y = curve
    c = dmpplus.ClassicDMP(5).fit(t, y)
    assert c.alpha_x_ == pytest.approx(25 / 3)
    np.testing.assert_allclose(c.centers_, np.exp(-25 / 3 * np.linspace(0, 1, 5)))
    np.testing.assert_allclose(c.widths_[:-1], 1 / np.diff(c.centers_) ** 2)


def test_step_by_step_integrator_matches_rollout(curve):
    t, y = curve
    m = dmpplus.DMPPlus(10).fit(t, y)
    stepper, forcing = m.integrator()
    ys = [m.y0_]
    for k in range(1, t.size):
        ys.append(stepper.step(forcing(t[k]), m.dt_))
    np.testing.assert_allclose(ys, m.rollout(), atol=1e-10)


def test_unfitted_model_says_so():
    with pytest.raises(ValueError, match="not fitted"):
        dmpplus.DMPPlus().rollout()


def test_repr_and_params():
    m = dmpplus.DMPPlus(n_kernels=7, decay="exponential")
    assert m.get_params()["n_kernels"] == 7
    assert "decay='exponential'" in repr(m)


def test_select_n_kernels_returns_the_smallest_sufficient_model():
    t, y = smooth_curve()
    phi = 1e-7
    m = dmpplus.select_n_kernels(t, y, phi=phi, relative=False)
    assert m.mse_ < phi
    smaller = dmpplus.DMPPlus(m.n_kernels - 1).fit(t, y)
    assert dmpplus.mse(y, smaller.rollout()) >= phi
    assert (
        dmpplus.select_n_kernels(t, y, phi=phi, decay="exponential", relative=False).decay
        == "exponential"
    )


def test_select_n_kernels_says_when_phi_is_out_of_reach():
    t, y = smooth_curve(n_samples=21)
    with pytest.raises(ValueError, match="best was"):
        dmpplus.select_n_kernels(t, y, phi=1e-30, n_max=4)
