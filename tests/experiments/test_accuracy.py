"""Tests of the accuracy experiment (Fig. 2) and the MSE-vs-N sweep on a few characters."""

import numpy as np
import pytest

from apprentice.experiments import accuracy
from apprentice.experiments.methods import METHODS, Method


class Broken:
    def fit(self, t, y):
        raise ValueError("cannot learn this")


BROKEN = Method("broken", "broken", lambda n: Broken(), False)


def test_measure_real_methods_and_reports_failures(demos):
    specs = [(METHODS["dmpplus_linear"], 10), (METHODS["classic"], 20), (BROKEN, 5)]
    ticks = []
    res = accuracy.measure(demos, specs, tick=lambda: ticks.append(1))
    assert len(ticks) == len(demos) * len(specs)
    lin, cla, broken = res
    assert lin.keys == [d.key for d in demos]
    assert np.all(np.isfinite(lin.mse)) and np.all(lin.mse > 0)
    assert np.all(lin.fit_s > 0) and np.all(lin.rollout_s > 0)
    # characters fit in 1 cm: a reproduction error well below the character's size
    assert np.all(lin.mse < 1e-6) and np.all(cla.mse < 1e-5)
    assert np.all(np.isnan(broken.mse)) and len(broken.failures) == len(demos)
    assert "cannot learn this" in broken.failures[0][1]


def fake(name, mse):
    m = METHODS[name]
    mse = np.asarray(mse, float)
    n = len(mse)
    return accuracy.Measurement(
        m, 10, [f"c{i}" for i in range(n)], mse, np.full(n, 1e-3), np.full(n, 1e-3)
    )


def test_verdicts_follow_the_numbers(tmp_path):
    rng = np.random.default_rng(0)
    base = 10 ** rng.uniform(-9, -7, size=60)
    # linear and exponential equal up to noise, both 10x better than classic: supported
    noise = rng.uniform(0.95, 1.05, 60)
    same = [
        fake("dmpplus_linear", base),
        fake("dmpplus_exponential", base * noise),
        fake("classic", base * 10),
    ]
    sec = accuracy.accuracy_section({100.0: same}, tmp_path)
    assert sec.numbers["per_rate"]["100Hz"]["verdict"] == {
        "almost_identical": "supported",
        "linear_better_than_classic": True,
        "exponential_better_than_classic": True,
    }
    assert sec.verdict.count("**supported**") == 3
    assert (tmp_path / "fig2_accuracy.png").stat().st_size > 1000
    # linear 3x worse than exponential and no better than classic: not supported
    worse = [
        fake("dmpplus_linear", base * 3),
        fake("dmpplus_exponential", base),
        fake("classic", base * 3 * rng.uniform(0.9, 1.1, 60)),
    ]
    sec = accuracy.accuracy_section({100.0: worse}, tmp_path)
    v = sec.numbers["per_rate"]["100Hz"]["verdict"]
    assert v["almost_identical"] == "not supported"
    assert v["linear_better_than_classic"] is False
    assert v["exponential_better_than_classic"] is True
    assert "**not supported**" in sec.verdict


def test_rate_dependence_is_reported(tmp_path):
    base = np.linspace(1e-9, 1e-8, 30)
    good = [
        fake("dmpplus_linear", base),
        fake("dmpplus_exponential", base * 1.01),
        fake("classic", base * 10),
    ]
    bad = [
        fake("dmpplus_linear", base * 20),
        fake("dmpplus_exponential", base * 1.01),
        fake("classic", base * 10),
    ]
    sec = accuracy.accuracy_section({100.0: good, 50.0: good}, tmp_path)
    assert "do not depend on the assumed sampling rate" in sec.verdict
    sec = accuracy.accuracy_section({100.0: good, 50.0: bad}, tmp_path)
    assert "some verdicts change" in sec.verdict


@pytest.mark.parametrize(
    ("ratio_le", "ratio_lc", "grade"),
    [
        (1.0, 0.1, "supported"),
        (0.62, 0.1, "partly"),
        (0.62, 0.7, "not supported"),
        (0.3, 0.01, "not supported"),
    ],
)
def test_identical_grades(ratio_le, ratio_lc, grade):
    assert accuracy._identical(ratio_le, ratio_lc) == grade


def test_sweep_kernels_mse_falls(demos, tmp_path):
    methods = [METHODS["dmpplus_linear"], METHODS["dmpplus_exponential"]]
    sweep = accuracy.sweep_kernels(demos[:4], methods, [4, 10, 20])
    sec = accuracy.kernels_sweep_section(sweep, methods, 4, tmp_path)
    med = sec.numbers["median_mse"]["dmpplus_linear"]
    assert med[20] < med[10] < med[4]
    assert sec.numbers["trend"]["dmpplus_linear"]["monotone"] is True
    assert (tmp_path / "mse_vs_kernels.png").exists()
