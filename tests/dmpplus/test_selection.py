"""select_n_kernels' threshold does not depend on the units of the demonstration."""

import warnings

import numpy as np
import pytest

import dmpplus


def figure_eight(n_samples=201, size=1.0):
    t = np.linspace(0.0, 2.0, n_samples)
    s = 2 * np.pi * t / t[-1]
    return t, size * np.c_[np.sin(s), np.sin(s) * np.cos(s)]


@pytest.mark.parametrize("phi", [1e-4, 1e-6])
def test_metres_and_millimetres_give_the_same_n(phi):
    t, y = figure_eight(size=0.1)
    in_m = dmpplus.select_n_kernels(t, y, phi=phi)
    in_mm = dmpplus.select_n_kernels(t, 1000 * y, phi=phi)
    assert in_m.n_kernels == in_mm.n_kernels
    assert in_mm.n_kernels < len(t)
    # the threshold is phi times the extent squared, in the units of y
    extent = np.ptp(1000 * y, axis=0).max()
    assert in_mm.mse_ < phi * extent**2
    smaller = dmpplus.DMPPlus(in_mm.n_kernels - 1).fit(t, 1000 * y)
    assert dmpplus.mse(1000 * y, smaller.rollout()) >= phi * extent**2


def test_an_absolute_phi_is_still_there():
    t, y = figure_eight(size=100.0)  # millimetres
    absolute = dmpplus.select_n_kernels(t, y, phi=1e-2, relative=False)
    assert absolute.mse_ < 1e-2
    relative = dmpplus.select_n_kernels(t, y, phi=1e-2 / np.ptp(y, axis=0).max() ** 2)
    assert relative.n_kernels == absolute.n_kernels


def test_more_kernels_than_samples_warns():
    t = np.linspace(0.0, 0.14, 15)
    y = np.cumsum(np.random.default_rng(0).normal(size=(15, 2)), axis=0)  # a jagged walk
    with pytest.warns(UserWarning, match=r"chose 20 kernels for 15 samples"):
        m = dmpplus.select_n_kernels(t, y, phi=1.0, n_min=20)  # the search starts above 15
    assert m.n_kernels == 20


def test_a_reasonable_choice_does_not_warn():
    t, y = figure_eight()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dmpplus.select_n_kernels(t, y, phi=1e-5)


def test_a_relative_phi_needs_a_movement():
    t = np.linspace(0, 1, 20)
    with pytest.raises(ValueError, match=r"does not move .* relative=False"):
        dmpplus.select_n_kernels(t, np.ones((20, 2)))
