"""Tests of the choosing-N and speed experiments."""

import numpy as np
import pytest

from apprentice.experiments import kernels, speed
from apprentice.experiments.accuracy import Measurement
from apprentice.experiments.methods import METHODS


def test_choose_n_grows_as_phi_tightens(demos, tmp_path):
    picked = kernels.choose_n(demos[:4], [1e-6, 1e-8])
    loose, tight = picked[1e-6]["n"], picked[1e-8]["n"]
    assert all(a is not None for a in loose)
    assert all(b is None or b >= a for a, b in zip(loose, tight, strict=True))
    sec = kernels.choosing_n_section(picked, tmp_path)
    assert sec.numbers["median_grows_as_phi_tightens"] is True
    assert (tmp_path / "choosing_n.png").exists()


def test_speed_ratios():
    def timed(name, fit, roll):
        n = 5
        return Measurement(
            METHODS[name], 10, ["k"] * n, np.ones(n), np.full(n, fit), np.full(n, roll)
        )

    sec = speed.speed_section(
        [timed("dmpplus_linear", 1e-4, 1e-4), timed("movement_primitives", 1e-3, 2e-3)],
        100.0,
        ["pydmps"],
    )
    mp = sec.numbers["methods"]["movement_primitives"]
    assert mp["ratio_to_dmpplus_linear"] == 15.0
    assert mp["total_ms"]["median"] == 3.0
    assert "**meets**" in sec.verdict and "pydmps" in sec.verdict
    sec = speed.speed_section(
        [timed("dmpplus_linear", 1e-3, 1e-3), timed("movement_primitives", 1e-3, 2e-3)], 100.0
    )
    assert "**misses**" in sec.verdict


@pytest.mark.filterwarnings("ignore:select_n_kernels chose:UserWarning")  # N > samples, on purpose
def test_choose_n_matches_a_search_from_two(demos):
    import dmpplus

    picked = kernels.choose_n(demos[:3], [1e-7, 1e-9])
    for phi in (1e-7, 1e-9):
        for d, n in zip(demos[:3], picked[phi]["n"], strict=True):
            direct = dmpplus.select_n_kernels(d.t, d.y, phi=phi, n_max=2 * len(d.t), relative=False)
            assert n == direct.n_kernels
