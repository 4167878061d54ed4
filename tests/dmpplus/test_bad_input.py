import numpy as np
import pytest

import dmpplus

from .conftest import smooth_curve

T, Y = smooth_curve(n_samples=21)


@pytest.mark.parametrize(
    ("t", "y", "message"),
    [
        (T, np.where(np.arange(21)[:, None] == 7, np.nan, Y), r"y\[7, 0\] is nan"),
        (T, np.where(np.arange(21)[:, None] == 3, np.inf, Y), r"y\[3, 0\] is inf"),
        (np.where(np.arange(21) == 4, np.nan, T), Y, r"t\[4\] is nan"),
        (T[:2], Y[:2], "at least 3 samples"),
        (T[::-1], Y, "strictly increasing"),
        (np.r_[T[:5], T[4], T[6:]], Y, r"t\[4\]=.* is followed by t\[5\]"),
        (T, Y[:-1], "disagree on the number of samples"),
        ([T, T], [Y], "a list of as many position arrays"),
        ([T, T], [Y, Y[:, :1]], "demonstration 1 has 1 dimensions"),
        ([T, T[::-1]], [Y, Y], "demonstration 1: t must be strictly increasing"),
        (T, Y[:, :, None], "must have shape"),
        (T[:, None], Y, "one-dimensional"),
        ("0 1 2", Y, "array of times"),
    ],
)
def test_bad_demonstrations_are_named(t, y, message):
    with pytest.raises((ValueError, TypeError), match=message):
        dmpplus.DMPPlus(5).fit(t, y)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_kernels": 1}, "n_kernels must be at least 2"),
        ({"n_kernels": 2.5}, "n_kernels must be an integer"),
        ({"p": 3, "q": 3}, "p must be smaller than q"),
        ({"p": -1}, "p must be a finite number > 0"),
        ({"decay": "cubic"}, "decay must be one of"),
        ({"alpha_z": 0}, "alpha_z must be"),
        ({"alpha_x": float("nan")}, "alpha_x must be"),
    ],
)
def test_bad_hyper_parameters_are_named_at_fit(kwargs, message):
    model = dmpplus.DMPPlus(**kwargs)  # stored as given, validated in fit
    with pytest.raises((ValueError, TypeError), match=message):
        model.fit(T, Y)


@pytest.mark.parametrize(
    "model",
    [dmpplus.DMPPlus(5), dmpplus.DMPPlus(5, decay="exponential"), dmpplus.ClassicDMP(5)],
    ids=type,
)
@pytest.mark.parametrize("y", [1.7e308 * np.sign(Y - 0.5), 1e151 * Y, 1e200 + 1e190 * Y])
def test_positions_too_large_to_integrate_are_refused(model, y):
    # the first spans more than the largest float; the others are finite but their target
    # forcing, reproduction or squared error would overflow
    with pytest.raises(ValueError, match=r"^y holds positions up to .* span more than the 1e\+150"):
        model.fit(T, y)


def test_the_largest_extent_learns_a_finite_model():
    scale = 0.9 * dmpplus._validation.MAX_EXTENT / float(np.ptp(Y, axis=0).max())
    model = dmpplus.DMPPlus(5).fit(T, scale * Y)
    error = dmpplus.mse(scale * Y, model.rollout())
    assert np.isfinite(error) and error < 1e-2 * (scale * float(np.ptp(Y))) ** 2
    assert np.isfinite(model.rollout(tau=0.5)).all()


def test_classic_dmp_checks_too():
    with pytest.raises(ValueError, match="n_kernels must be at least 2"):
        dmpplus.ClassicDMP(n_kernels=0).fit(T, Y)
    with pytest.raises(ValueError, match="learns from one demonstration, got 2"):
        dmpplus.ClassicDMP(5).fit([T, T], [Y, Y])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tau": 0}, "tau must be a finite number > 0"),
        ({"goal": [1, 2, 3]}, r"goal must have shape \(2,\)"),
        ({"y0": [np.nan, 0]}, r"y0 must be finite: y0\[0\] is nan"),
        ({"t": [0, 1, 0.5]}, "strictly increasing"),
    ],
)
def test_bad_rollout_arguments_are_named(kwargs, message):
    m = dmpplus.DMPPlus(5).fit(T, Y)
    with pytest.raises(ValueError, match=message):
        m.rollout(**kwargs)


def test_mse_needs_matching_shapes():
    with pytest.raises(ValueError, match="same shape"):
        dmpplus.mse(Y, Y[:-1])
