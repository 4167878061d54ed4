import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import dmpplus

from .conftest import handwriting, smooth_curve

T, Y = smooth_curve()


@pytest.fixture(scope="module")
def uji():
    return handwriting()


def _concatenate(first_y, second_y):
    """The second trajectory started at the first's end, as join places it."""
    return np.vstack([first_y, second_y[1:] + (first_y[-1] - second_y[0])])


# -- scaling -------------------------------------------------------------------------------


@given(
    st.integers(30, 200),
    st.integers(2, 40),
    st.floats(0.01, 0.99),
    st.booleans(),
    st.integers(0, 2**31),
)
def test_scaling_leaves_the_trajectory_unchanged(n, n_kernels, r, left, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n)
    y = np.cumsum(rng.normal(size=(n, 2)), axis=0)
    model = dmpplus.DMPPlus(n_kernels).fit(t, y)
    scaled = (dmpplus.scale_left if left else dmpplus.scale_right)(model, r)
    amplitude = np.ptp(model.rollout())
    assert np.abs(scaled.rollout() - model.rollout()).max() < 1e-9 * amplitude


def test_scale_left_follows_the_derived_maps():
    m = dmpplus.DMPPlus(8).fit(T, Y)
    r = 0.3
    s = dmpplus.scale_left(m, r)
    np.testing.assert_allclose(s.weights_, m.weights_ / r)
    np.testing.assert_allclose(s.biases_, m.biases_ + (r - 1) * m.weights_ / r)
    np.testing.assert_allclose(s.centers_, 1 - (1 - m.centers_) * r)
    np.testing.assert_allclose(s.widths_, m.widths_ / r**2)
    np.testing.assert_allclose(s.radii_, m.radii_ * r)
    assert s.centers_.min() == pytest.approx(1 - r)  # [1 - r, 1], not [r, 1]


def test_scale_right_follows_the_derived_maps():
    m = dmpplus.DMPPlus(8).fit(T, Y)
    r = 0.3
    s = dmpplus.scale_right(m, r)
    np.testing.assert_allclose(s.weights_, m.weights_ / r)
    np.testing.assert_allclose(s.biases_, m.biases_)
    np.testing.assert_allclose(s.centers_, r * m.centers_)
    np.testing.assert_allclose(s.widths_, m.widths_ / r**2)
    assert s.phase_start_ == pytest.approx(r)


@pytest.mark.parametrize("r", [0, 1, -0.5, 1.5, float("nan")])
def test_ratio_outside_the_unit_interval_is_refused(r):
    m = dmpplus.DMPPlus(8).fit(T, Y)
    with pytest.raises(ValueError, match=r"r must lie in \(0, 1\)"):
        dmpplus.scale_left(m, r)


@pytest.mark.parametrize("model", [dmpplus.DMPPlus(8, decay="exponential"), dmpplus.ClassicDMP(8)])
def test_surgery_refuses_other_formulations(model):
    model.fit(T, Y)
    linear = dmpplus.DMPPlus(8).fit(T, Y)
    with pytest.raises(ValueError, match="decay='linear'"):
        dmpplus.scale_right(model, 0.5)
    with pytest.raises(ValueError, match="decay='linear'"):
        dmpplus.join(linear, model)
    with pytest.raises(ValueError, match="decay='linear'"):
        dmpplus.insert(model, 0.2, 0.4, T[:20], Y[:20])


# -- joining -------------------------------------------------------------------------------


def _pair(n_kernels=10):
    t2 = np.linspace(0, 0.8, 161)
    y2 = np.c_[np.cos(2 * t2), np.sin(3 * t2)]
    first = dmpplus.DMPPlus(n_kernels).fit(T, Y)
    second = dmpplus.DMPPlus(n_kernels).fit(t2, y2)
    return first, second, y2


def test_join_runs_on_eq_9_towards_the_shifted_goal():
    first, second, _ = _pair()
    joined = dmpplus.join(first, second)
    total = first.duration_ + second.duration_
    assert joined.duration_ == pytest.approx(total)
    assert joined.phase_period_ == pytest.approx(total)  # xd = -1 / (T1 + T2), eq. (9)
    np.testing.assert_allclose(joined.goal_, second.goal_ + first.goal_ - second.y0_)
    np.testing.assert_allclose(joined.y0_, first.y0_)
    assert joined.n_kernels_ == first.n_kernels_ + second.n_kernels_ - 1
    assert joined.rollout().shape == (first.n_samples_ + second.n_samples_ - 1, 2)


def test_join_accounts_for_the_goal_shift_exactly():
    """Before the junction's kernels act, the joined model IS the first model.

    The first part runs towards the joined goal, so its attractor term differs by
    alpha_z * beta_z * delta; the bias shift cancels that exactly, up to the epsilon of eq. (2)
    (a relative 1e-8 of the shift). Without it, the first part drifts away, which the second
    half of the test shows.
    """
    first, second, _ = _pair()
    joined = dmpplus.join(first, second)
    x = joined.phase_system.analytical_solution(first.default_times())
    relearned = joined.relearned_kernels_
    reach = (joined.centers_[relearned] + joined.radii_[relearned]).max()
    untouched = x > reach
    assert untouched.sum() > 100
    np.testing.assert_allclose(
        joined.rollout()[: first.n_samples_][untouched], first.rollout()[untouched], atol=1e-7
    )
    unshifted = copy.deepcopy(joined)
    first_part = unshifted.centers_ > 1 - first.duration_ / joined.duration_
    delta = second.goal_ - second.y0_
    unshifted.biases_[first_part] += joined.gains.alpha_z * joined.gains.beta_z * delta
    drift = np.abs(unshifted.rollout()[: first.n_samples_][untouched] - first.rollout()[untouched])
    assert drift.max() > 1e-3


@pytest.mark.parametrize("n_kernels", [10, 100, 1000])
def test_join_relearns_a_constant_number_of_kernels(n_kernels):
    t = np.linspace(0, 20, 20001)
    y = np.c_[np.sin(t), np.cos(0.7 * t)]
    first = dmpplus.DMPPlus(n_kernels).fit(t, y)
    second = dmpplus.DMPPlus(n_kernels).fit(t[:10001], y[:10001] ** 2)
    joined = dmpplus.join(first, second)
    assert len(joined.relearned_kernels_) == 3  # floor(2 q / p) with p = 2, q = 3


def test_join_is_as_smooth_at_the_junction_as_batch_learning():
    first, second, y2 = _pair(n_kernels=20)
    joined = dmpplus.join(first, second)
    y = _concatenate(Y, y2)
    batch = dmpplus.DMPPlus(joined.n_kernels_).fit(first.dt_ * np.arange(len(y)), y)
    k = first.n_samples_ - 1
    window = slice(k - 15, k + 15)
    # eq. (10) follows the velocity corner the two rollouts leave at the junction more closely
    # than LWR did (jumps were within 1.5x); on this pair, whose corner is sharp, the peak
    # acceleration is 1.63x batch learning's (UJI median: 1.2-1.3x, bench_surgery.py)
    peak_join = np.abs(joined.simulate().ydd[window]).max()
    peak_batch = np.abs(batch.simulate().ydd[window]).max()
    assert peak_join <= 2.0 * peak_batch
    for name, bound in (("yd", 2.0), ("ydd", 3.0)):  # measured 1.6x and 2.7x
        jumps_join = np.abs(np.diff(getattr(joined.simulate(), name)[window], axis=0)).max()
        jumps_batch = np.abs(np.diff(getattr(batch.simulate(), name)[window], axis=0)).max()
        assert jumps_join <= bound * jumps_batch


def test_join_matches_batch_learning_on_uji_pairs(uji):
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(80):
        a, b = (uji[i] for i in rng.choice(len(uji), 2, replace=False))
        joined = dmpplus.join(dmpplus.DMPPlus(10).fit(a.t, a.y), dmpplus.DMPPlus(10).fit(b.t, b.y))
        y = _concatenate(a.y, b.y)
        batch = dmpplus.DMPPlus(joined.n_kernels_).fit(a.t[1] * np.arange(len(y)), y)
        ratios.append(dmpplus.mse(y, joined.rollout()) / dmpplus.mse(y, batch.rollout()))
    # least-squares join: 1.07 on writers 1-2 (the tests' data); the LWR one it replaced, 1.68
    assert np.median(ratios) <= 1.2


def test_join_leaves_its_inputs_untouched():
    first, second, _ = _pair()
    before = copy.deepcopy((first.__dict__, second.__dict__))
    dmpplus.join(first, second)
    for was, now in zip(before, (first.__dict__, second.__dict__), strict=True):
        for key, value in was.items():
            np.testing.assert_array_equal(now[key], value)


def test_join_refuses_mismatched_models():
    first, second, _ = _pair()
    with pytest.raises(ValueError, match="2-dimensional model with a 1-dimensional"):
        dmpplus.join(first, dmpplus.DMPPlus(5).fit(T, Y[:, 0]))
    with pytest.raises(ValueError, match="different gains"):
        dmpplus.join(first, dmpplus.DMPPlus(5, alpha_z=30).fit(T, Y))
    with pytest.raises(ValueError, match="not a scaled one"):
        dmpplus.join(dmpplus.scale_left(first, 0.5), second)


def test_models_learned_at_different_steps_join():
    """Models are curves in time: two recordings at 0.02204 s and 0.02193 s join."""
    t1, t2 = np.arange(46) * 0.02204, np.arange(46) * 0.02193
    first = dmpplus.DMPPlus(10).fit(t1, np.c_[np.sin(3 * t1), t1])
    second = dmpplus.DMPPlus(10).fit(t2, np.c_[np.cos(2 * t2), t2**2])
    joined = dmpplus.join(first, second)
    assert joined.duration_ == pytest.approx(first.duration_ + second.duration_)
    t = np.r_[t1, t1[-1] + t2[1:]]
    y = np.vstack([first.rollout(t=t1), second.rollout(t=t2)[1:] + first.goal_ - second.y0_])
    assert np.abs(joined.rollout(t=t) - y).max() < 0.05 * np.ptp(y)


def test_relearning_on_its_own_rollout_changes_nothing():
    """Eq. (10) is a projection: re-learning kernels on the model's own curve gives them back
    (without the jerk term, which trades a little position for smoothness)."""
    from dmpplus.relearning import fit_through_integrator

    m = dmpplus.DMPPlus(12).fit(T, Y)
    free = np.array([4, 5, 6])
    w, b = fit_through_integrator(
        m, free, m.default_times(), m.rollout(), quadrature=False, smoothing=0.0
    )
    np.testing.assert_allclose(w, m.weights_[free], rtol=1e-5, atol=1e-6 * np.abs(m.weights_).max())
    np.testing.assert_allclose(b, m.biases_[free], rtol=1e-5, atol=1e-6 * np.abs(m.biases_).max())


def test_joined_model_round_trips_through_json(tmp_path):
    first, second, _ = _pair()
    joined = dmpplus.join(first, second)
    joined.save(tmp_path / "j.json")
    loaded = dmpplus.load(tmp_path / "j.json")
    np.testing.assert_array_equal(loaded.rollout(), joined.rollout())
    np.testing.assert_array_equal(loaded.relearned_kernels_, joined.relearned_kernels_)


# -- insertion -----------------------------------------------------------------------------


def _segment_for(model, k_a, k_b, factor):
    """A new stretch ``factor`` times as long, starting and ending on the learned path."""
    old = model.rollout()
    n = round((k_b - k_a) * factor) + 1
    s = np.linspace(0, 1, n)[:, None]
    bump = np.sin(np.pi * s) * np.array([0.2, -0.1])
    return old[k_a] + (old[k_b] - old[k_a]) * s + bump


@pytest.mark.parametrize("factor", [2.0, 0.5])
def test_insert_gives_the_new_length_and_keeps_the_front(factor):
    m = dmpplus.DMPPlus(20).fit(T, Y)
    k_a, k_b = 60, 120
    seg = _segment_for(m, k_a, k_b, factor)
    t_new = 3.0 + m.dt_ * np.arange(len(seg))  # times may start anywhere
    out = dmpplus.insert(m, k_a * m.dt_, k_b * m.dt_, t_new, seg)
    t_m = m.dt_ * (len(seg) - 1)
    assert out.duration_ == pytest.approx(m.duration_ - (k_b - k_a) * m.dt_ + t_m)
    np.testing.assert_allclose(out.goal_, m.goal_)
    reach = max(out.centers_[out.relearned_kernels_] + out.radii_[out.relearned_kernels_])
    x = out.phase_system.analytical_solution(out.default_times())
    front = x > reach
    np.testing.assert_allclose(out.rollout()[front], m.rollout()[: front.sum()], atol=1e-10)
    edited = np.vstack([m.rollout()[:k_a], seg, m.rollout()[k_b + 1 :]])
    assert np.sqrt(dmpplus.mse(edited, out.rollout())) < 0.02 * np.ptp(Y)


@pytest.mark.parametrize("n_kernels", [10, 100, 1000])
def test_insert_relearns_a_constant_number_of_old_kernels(n_kernels):
    t = np.linspace(0, 20, 20001)
    y = np.c_[np.sin(t), np.cos(0.7 * t)]
    m = dmpplus.DMPPlus(n_kernels).fit(t, y)
    k_a, k_b = 8000, 8500
    seg = _segment_for(m, k_a, k_b, 2.0)
    out = dmpplus.insert(m, t[k_a], t[k_b], t[: len(seg)], seg, n_kernels=5)
    assert len(out.new_kernels_) == 5
    old_relearned = np.setdiff1d(out.relearned_kernels_, out.new_kernels_)
    assert len(old_relearned) <= 2 * (3 // 2 + 1)  # at most floor(q/p) + 1 on each side


def test_insert_matches_batch_learning_on_uji(uji):
    rng = np.random.default_rng(1)
    ratios = []
    long_enough = [d for d in uji if len(d.y) >= 40]
    for _ in range(60):
        a, b = (long_enough[i] for i in rng.choice(len(long_enough), 2, replace=False))
        m = dmpplus.DMPPlus(10).fit(a.t, a.y)
        old = m.rollout()
        k_a, k_b = len(a.y) // 3, 2 * len(a.y) // 3
        n = min(len(b.y), round((k_b - k_a) * rng.uniform(0.5, 2.0)) + 1)
        seg = b.y[:n] - b.y[0] + old[k_a]
        seg += (old[k_b] - seg[-1]) * np.linspace(0, 1, n)[:, None]
        out = dmpplus.insert(m, a.t[k_a], a.t[k_b], a.t[:n], seg)
        edited = np.vstack([old[:k_a], seg, old[k_b + 1 :]])
        batch = dmpplus.DMPPlus(out.n_kernels_).fit(a.t[1] * np.arange(len(edited)), edited)
        ratios.append(dmpplus.mse(edited, out.rollout()) / dmpplus.mse(edited, batch.rollout()))
    assert np.median(ratios) <= 1.5


def test_insert_blends_nearby_ends_and_refuses_far_ones():
    m = dmpplus.DMPPlus(20).fit(T, Y)
    seg = _segment_for(m, 50, 100, 1.0)
    exact = dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], seg)
    near = seg + 0.02  # 2% of the extent off at both ends: the blend removes it
    blended = dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], near)
    np.testing.assert_allclose(blended.rollout(), exact.rollout(), atol=1e-12)
    with pytest.raises(ValueError, match=r"start is 0\.7\d* away .* \(tolerance 0\.1"):
        dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], seg + 0.5)


def test_insert_by_phase_is_insert_by_time():
    m = dmpplus.DMPPlus(20).fit(T, Y)
    seg = _segment_for(m, 50, 100, 1.5)
    by_time = dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], seg)
    by_phase = dmpplus.insert_phase(m, 0.75, 0.5, T[: len(seg)], seg)
    np.testing.assert_allclose(by_phase.rollout(), by_time.rollout())


def test_insert_resamples_a_segment_recorded_at_another_rate():
    m = dmpplus.DMPPlus(20).fit(T, Y)
    seg = _segment_for(m, 50, 100, 1.0)  # 51 samples at dt = 5 ms
    t_fast = np.linspace(0, 0.25, 101)  # the same stretch recorded at 400 Hz
    fine = np.array([np.interp(t_fast, T[:51], seg[:, d]) for d in range(2)]).T
    out = dmpplus.insert(m, 0.25, 0.5, t_fast, fine)
    assert out.n_samples_ == m.n_samples_
    assert out.duration_ == pytest.approx(m.duration_)


def test_insert_with_phi_chooses_the_segment_kernels():
    m = dmpplus.DMPPlus(20).fit(T, Y)
    seg = _segment_for(m, 50, 100, 2.0)
    coarse = dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], seg, phi=1e-3)
    fine = dmpplus.insert(m, 0.25, 0.5, T[: len(seg)], seg, phi=1e-9)
    assert coarse.n_kernels_ < fine.n_kernels_


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.5, 0.25), "t_start must be before t_end"),
        ((0.5, 1.5), "outside the movement"),
        ((-0.5, 0.5), "outside the movement"),
        ((0.5, 0.501), "shorter than one sample"),
    ],
)
def test_insert_refuses_bad_stretches(args, message):
    m = dmpplus.DMPPlus(20).fit(T, Y)
    with pytest.raises(ValueError, match=message):
        dmpplus.insert(m, *args, T[:30], Y[:30])


def test_insert_refuses_mismatched_dimensions():
    m = dmpplus.DMPPlus(20).fit(T, Y)
    with pytest.raises(ValueError, match="y_new has 1 dimensions but the model has 2"):
        dmpplus.insert(m, 0.2, 0.4, T[:30], Y[:30, 0])
    with pytest.raises(ValueError, match="x1 must be greater than x2"):
        dmpplus.insert_phase(m, 0.2, 0.4, T[:30], Y[:30])


def test_surgery_never_changes_a_constructor_argument():
    m = dmpplus.DMPPlus(10, p=1.5, q=2.5).fit(T, Y)
    seg = m.rollout()[50:101]
    for out in (
        dmpplus.join(m, m),
        dmpplus.insert(m, 0.25, 0.5, T[:51], seg, n_kernels=7),
        dmpplus.scale_left(m, 0.5),
        dmpplus.scale_right(m, 0.5),
    ):
        assert out.get_params() == m.get_params()
    assert dmpplus.join(m, m).n_kernels == 10 and dmpplus.join(m, m).n_kernels_ == 19


def test_join_without_smoothing_follows_the_two_curves_closer():
    """smoothing=0 makes eq. (10) pure least squares on position: no farther from the curves
    end to end than the smoothed default, which trades position for a smoother junction."""
    first, second, _ = _pair()
    t = np.r_[first.default_times(), first.duration_ + second.default_times()[1:]]
    y = np.vstack([first.rollout(), second.rollout()[1:] - second.y0_ + first.goal_])
    exact = dmpplus.mse(y, dmpplus.join(first, second, smoothing=0.0).rollout(t=t))
    smooth = dmpplus.mse(y, dmpplus.join(first, second).rollout(t=t))
    assert exact <= smooth


@pytest.mark.parametrize("bad", [-0.1, float("nan"), "much"])
def test_join_refuses_a_bad_smoothing(bad):
    first, second, _ = _pair()
    with pytest.raises((ValueError, TypeError), match="smoothing must be a"):
        dmpplus.join(first, second, smoothing=bad)


def test_orientation_join_smooths_as_insert_does():
    """Orientation models join with relearning.SMOOTHING by default (see join)."""
    from dmpplus import relearning

    t = np.linspace(0.0, 1.0, 101)
    q = dmpplus.quaternion.exp(np.c_[np.sin(np.pi * t), 0.5 * t, 0 * t] / 2)
    a = dmpplus.QuaternionDMPPlus(10).fit(t, q)
    default = dmpplus.join(a, a).rollout()
    np.testing.assert_array_equal(
        default, dmpplus.join(a, a, smoothing=relearning.SMOOTHING).rollout()
    )
    assert (
        np.abs(default - dmpplus.join(a, a, smoothing=relearning.JOIN_SMOOTHING).rollout()).max()
        > 0
    )
