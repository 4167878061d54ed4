import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import dmpplus
from dmpplus import quaternion as quat

T = np.linspace(0.0, 1.0, 101)

finite = st.floats(-1e3, 1e3, allow_nan=False)
quaternions = arrays(float, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-3)
#: rotation vectors of quaternions away from -1, where log is defined (|r| < pi)
rotation_vectors = arrays(float, 3, elements=st.floats(-1.8, 1.8))


def unit(q):
    return np.asarray(q) / np.linalg.norm(q)


def turning(t, scale=1.0, phase=0.0):
    """A smooth orientation trajectory (n, 4), turning about a moving axis."""
    s = t / t[-1]
    r = scale * np.c_[0.8 * s + phase, np.sin(np.pi * s), 0.5 * s**2 - phase * s]
    return quat.exp(r / 2.0)


def angle(q, q_hat):
    dots = np.clip(np.abs(np.sum(q * q_hat, axis=-1)), 0.0, 1.0)
    return 2.0 * np.arccos(dots)


# -- the maps --------------------------------------------------------------------------------


@given(quaternions)
def test_exp_of_log_is_the_quaternion(q):
    q = unit(q)
    if q[0] < -1 + 1e-6:  # log(-1) is undefined (any axis)
        return
    np.testing.assert_allclose(quat.exp(quat.log(q)), q, atol=1e-9)


@given(rotation_vectors)
def test_log_of_exp_is_the_vector_and_exp_keeps_unit_norm(r):
    q = quat.exp(r)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-12
    np.testing.assert_allclose(quat.log(q), r, atol=1e-9)


@given(quaternions)
def test_q_and_minus_q_are_one_rotation(q):
    q = unit(q)
    if abs(q[0]) > 1 - 1e-6:  # the identity and -1: no axis to compare
        return
    a, b = quat.log(q), quat.log(-q)
    # the same axis, angles theta and pi - theta in opposite directions: a rotation by 2|a|
    # about a/|a| equals one by 2|b| about b/|b|
    assert np.linalg.norm(a) + np.linalg.norm(b) == pytest.approx(np.pi)
    np.testing.assert_allclose(a / np.linalg.norm(a), -b / np.linalg.norm(b), atol=1e-6)


@given(quaternions, quaternions)
def test_product_is_rotation_composition(a, b):
    a, b = unit(a), unit(b)
    ab = quat.multiply(a, b)
    assert abs(np.linalg.norm(ab) - 1.0) < 1e-12
    np.testing.assert_allclose(quat.multiply(ab, quat.conjugate(b)), a, atol=1e-12)


def test_a_rotation_by_theta_is_exp_of_half_theta_times_the_axis():
    q = quat.exp(np.array([0.0, 0.0, np.pi / 4]))  # 90 degrees about z
    v = quat.multiply(quat.multiply(q, [0.0, 1.0, 0.0, 0.0]), quat.conjugate(q))
    np.testing.assert_allclose(v, [0, 0, 1, 0], atol=1e-15)


@given(st.lists(st.booleans(), min_size=5, max_size=5))
def test_continuous_undoes_any_sign_flips(flips):
    q = turning(np.linspace(0, 1, 5))
    flipped = np.where(np.array(flips)[:, None], -q, q)
    np.testing.assert_allclose(quat.continuous(flipped, reference=q[0]), q)


def test_normalize_names_a_non_unit_quaternion():
    q = turning(T)
    q[7] *= 1.5
    with pytest.raises(ValueError, match=r"q\[7\] has norm 1\.5"):
        quat.normalize(q)


# -- learning and reproduction ----------------------------------------------------------------


def test_quaternion_dmp_reproduces_its_demonstration_and_is_unit():
    q = turning(T, scale=2.0)
    m = dmpplus.QuaternionDMPPlus(20).fit(T, q)
    out = m.rollout()
    assert out.shape == (101, 4)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    assert angle(q, out).max() < 1e-3


def test_sign_flips_in_the_recording_change_nothing():
    q = turning(T, scale=2.0)
    flipped = q.copy()
    flipped[1::3] *= -1
    a = dmpplus.QuaternionDMPPlus(10).fit(T, q).rollout()
    b = dmpplus.QuaternionDMPPlus(10).fit(T, flipped).rollout()
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_a_turn_of_more_than_pi_keeps_its_way_round():
    r = np.c_[np.linspace(0, 1.6 * np.pi, 101), np.zeros((101, 2))]  # 288 degrees about x
    q = quat.exp(r / 2)
    out = dmpplus.QuaternionDMPPlus(20).fit(T, q).rollout()
    assert angle(q, out).max() < 1e-3


def test_a_new_goal_is_reached_and_either_sign_is_the_same_goal():
    m = dmpplus.QuaternionDMPPlus(10).fit(T, turning(T))
    goal = quat.exp(np.array([0.3, -0.2, 0.4]))
    a = m.rollout(goal=goal, t=np.linspace(0, 3, 301))
    b = m.rollout(goal=-goal, t=np.linspace(0, 3, 301))
    np.testing.assert_allclose(a, b, atol=1e-12)
    assert angle(a[-1], goal) < 1e-3


def test_cartesian_dmp_learns_position_and_orientation_on_one_phase():
    q = turning(T, scale=1.5)
    p = np.c_[np.sin(T), T**2, np.cos(3 * T)]
    y = np.c_[p, q]
    m = dmpplus.CartesianDMPPlus(20).fit(T, y)
    out = m.rollout()
    assert out.shape == (101, 7)
    assert dmpplus.mse(p, out[:, :3]) < 1e-8
    assert angle(q, out[:, 3:]).max() < 1e-3
    assert m.dmp_.n_dims_ == 6 and m.goal_.shape == (7,)


def test_the_lines_minimise_the_reproduction_error():
    """Learning is least squares on the rollout: moving any line makes the reproduction worse,
    and the reproduction is closer than that of lines learned by LWR (the DMPPlus's)."""
    y = np.c_[np.sin(3 * T), T**2, np.cos(5 * T), turning(T, scale=2.0)]
    m = dmpplus.CartesianDMPPlus(8).fit(T, y)
    chart = np.c_[
        y[:, :3], 2 * quat.log(quat.multiply(m.goal_quaternion_, quat.conjugate(y[:, 3:])))
    ]
    err = dmpplus.mse(chart, m.dmp_.rollout())
    lwr = dmpplus.DMPPlus(8).fit(T, chart)
    assert err < 0.5 * dmpplus.mse(chart, lwr.rollout())
    rng = np.random.default_rng(0)
    for _ in range(5):
        moved = copy.deepcopy(m.dmp_)
        moved.weights_ = moved.weights_ + 1e-2 * rng.normal(size=moved.weights_.shape)
        moved.biases_ = moved.biases_ + 1e-2 * rng.normal(size=moved.biases_.shape)
        assert dmpplus.mse(chart, moved.rollout()) > err


@pytest.mark.parametrize("model", [dmpplus.CartesianDMPPlus, dmpplus.QuaternionDMPPlus])
def test_the_step_by_step_integrator_runs_the_rollouts_curve(model):
    q = turning(T, scale=1.5)
    y = np.c_[np.sin(T), T**2, 0 * T, q] if model is dmpplus.CartesianDMPPlus else q
    m = model(10).fit(T, y)
    goal = m.goal_.copy()
    goal[-4:] = quat.multiply(quat.exp([0.0, 0.2, 0.1]), goal[-4:])
    for kwargs in ({}, {"goal": goal, "tau": 1.5}):
        stepper, forcing = m.integrator(**kwargs)
        h = 0.0025
        t = h * np.arange(int(1.5 * 400) + 1)
        poses = [stepper.y] + [stepper.step(forcing(tk), h) for tk in t[1:]]
        np.testing.assert_allclose(np.array(poses), m.rollout(t=t, **kwargs), atol=1e-5)


@pytest.mark.parametrize(
    ("y", "message"),
    [
        (turning(T)[:, :3], r"shape \(n_samples, 4\)"),
        (turning(T) * 2, r"unit quaternions .* has norm 2"),
        (np.where(np.arange(101)[:, None] == 4, np.nan, turning(T)), r"y\[4, 0\] is nan"),
    ],
)
def test_bad_orientations_are_named(y, message):
    with pytest.raises(ValueError, match=message):
        dmpplus.QuaternionDMPPlus(5).fit(T, y)


def test_fitted_attributes_before_fit_raise_not_fitted():
    m = dmpplus.CartesianDMPPlus()
    for name in ("goal_", "dmp_", "n_kernels_"):
        with pytest.raises(dmpplus.NotFittedError, match="not fitted"):
            getattr(m, name)
    assert not hasattr(m, "goal_")


# -- join and insert --------------------------------------------------------------------------


def _joined_target(q1, q2):
    """The second movement's world-frame increments applied from the first one's goal."""
    return np.vstack([q1, quat.multiply(quat.multiply(q2[1:], quat.conjugate(q2[0])), q1[-1])])


@settings(deadline=None, max_examples=25)
@given(st.floats(0.2, 2.5), st.floats(-1.0, 1.0), st.integers(8, 30))
def test_join_performs_one_orientation_after_the_other(scale, phase, n):
    q1, q2 = turning(T, scale), turning(T, 1.0, phase)[::-1]
    a = dmpplus.QuaternionDMPPlus(n).fit(T, q1)
    b = dmpplus.QuaternionDMPPlus(n).fit(T, q2)
    joined = dmpplus.join(a, b)
    target = _joined_target(q1, q2)
    batch = dmpplus.QuaternionDMPPlus(joined.n_kernels_).fit(T[1] * np.arange(201), target)
    out = joined.rollout()
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(joined.goal_, target[-1], atol=1e-12)
    # as accurate as learning the whole at once, up to the junction's re-learning
    assert np.mean(angle(target, out) ** 2) <= 3.0 * np.mean(angle(target, batch.rollout()) ** 2)
    assert len(joined.relearned_kernels_) <= 3


def test_join_of_poses_moves_the_second_position_too():
    y1 = np.c_[np.c_[T, T**2, 0 * T], turning(T)]
    y2 = np.c_[np.c_[-T, T, T], turning(T, 0.5, 0.3)]
    joined = dmpplus.join(
        dmpplus.CartesianDMPPlus(15).fit(T, y1), dmpplus.CartesianDMPPlus(15).fit(T, y2)
    )
    out = joined.rollout()
    np.testing.assert_allclose(out[-1, :3], y1[-1, :3] + y2[-1, :3] - y2[0, :3], atol=1e-3)
    assert angle(out[-1, 3:], _joined_target(y1[:, 3:], y2[:, 3:])[-1]) < 1e-3


def test_join_keeps_the_constructor_arguments():
    a = dmpplus.QuaternionDMPPlus(10).fit(T, turning(T))
    assert dmpplus.join(a, a).n_kernels == 10


def test_join_refuses_a_position_model_after_an_orientation():
    a = dmpplus.QuaternionDMPPlus(10).fit(T, turning(T))
    with pytest.raises(ValueError, match="cannot join a QuaternionDMPPlus with a DMPPlus"):
        dmpplus.join(a, dmpplus.DMPPlus(10).fit(T, T))


@settings(deadline=None, max_examples=25)
@given(st.integers(20, 45), st.integers(50, 80), st.integers(15, 60), st.booleans())
def test_insert_replaces_a_stretch_of_orientation(k_a, k_b, n_new, flip):
    m = dmpplus.QuaternionDMPPlus(15).fit(T, turning(T, 1.5))
    old = m.rollout()
    # a new stretch from old[k_a] to old[k_b] along another path, any length, any sign
    s = np.linspace(0, 1, n_new)[:, None]
    miss = quat.log(quat.multiply(old[k_b], quat.conjugate(old[k_a])))
    wobble = np.c_[0.2 * np.sin(np.pi * s), 0 * s, 0 * s]
    seg = quat.multiply(quat.exp(s * miss + wobble), old[k_a])
    if flip:
        seg = -seg
    out = dmpplus.insert(m, T[k_a], T[k_b], T[:n_new], seg)
    edited = np.vstack([old[:k_a], seg * (-1 if flip else 1), old[k_b + 1 :]])
    got = out.rollout()
    assert got.shape == edited.shape
    batch = dmpplus.QuaternionDMPPlus(out.n_kernels_).fit(T[1] * np.arange(len(edited)), edited)
    assert np.mean(angle(edited, got) ** 2) <= 2.0 * np.mean(angle(edited, batch.rollout()) ** 2)
    np.testing.assert_array_equal(out.goal_, m.goal_)
