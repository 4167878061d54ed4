"""Tests of the insertion experiment (Fig. 6)."""

import numpy as np
import pytest

import dmpplus
from apprentice.experiments import insertion


def test_edit_replaces_the_segment_and_keeps_the_step():
    t = np.arange(6) * 0.1
    y = np.arange(12.0).reshape(6, 2)
    new = np.full((4, 2), -1.0)
    te, ye = insertion.edit(t, y, 2, 3, new)
    assert len(ye) == 6 - 2 + 4
    np.testing.assert_allclose(ye[:2], y[:2])
    np.testing.assert_allclose(ye[2:6], new)
    np.testing.assert_allclose(ye[6:], y[4:])
    np.testing.assert_allclose(np.diff(te), 0.1)
    with pytest.raises(ValueError, match="0 < i1 < i2"):
        insertion.edit(t, y, 0, 3, new)


def test_similarity_maps_end_points_and_keeps_shape():
    seg = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    out = insertion.similarity_onto(seg, np.array([1.0, 1.0]), np.array([1.0, 5.0]))
    np.testing.assert_allclose(out, [[1, 1], [-1, 3], [1, 5]], atol=1e-12)  # turned 90°, x2
    with pytest.raises(ValueError, match="same point"):
        insertion.similarity_onto(np.array([[0.0, 0], [1, 1], [0, 0]]), seg[0], seg[2])


def test_figurine_is_closed_and_the_new_head_is_almost_twice_as_long():
    fig = insertion.figurine()
    y, new = fig["y"], fig["y_new"]
    np.testing.assert_allclose(y[0], y[-1], atol=1e-12)
    np.testing.assert_allclose(new[0], y[fig["i1"]])
    np.testing.assert_allclose(new[-1], y[fig["i2"]])
    assert fig["ratio"] == pytest.approx(1.9, abs=0.05)
    step = np.linalg.norm(np.diff(y, axis=0), axis=1)
    assert step.max() < 1.2 * np.median(step)  # constant speed along the outline


def test_uji_cases(demos):
    cases = list(insertion.uji_cases(list(demos), 12, seed=3))
    assert len(cases) == 12
    assert sorted({c["ratio"] for c in cases}) == list(insertion.LENGTH_RATIOS)
    for c in cases:
        d = c["target"]
        assert len(c["piece"]) == round(c["ratio"] * (c["i2"] - c["i1"])) + 1
        assert c["donor"] != d.key
        chord = np.linalg.norm(c["piece"][-1] - c["piece"][0])
        assert 0.25 <= np.linalg.norm(d.y[c["i2"]] - d.y[c["i1"]]) / chord <= 4


@pytest.mark.parametrize("reference", ["learned", "demonstration"])
def test_insert_case(reference):

    fig = insertion.figurine()
    r = insertion.insert_case(
        fig["t"], fig["y"], fig["i1"], fig["i2"], fig["y_new"], 30, 16, reference=reference
    )
    assert r["y_insert"].shape == r["y"].shape == r["y_batch"].shape
    assert len(r["y"]) == len(fig["y"]) - (fig["i2"] - fig["i1"] + 1) + len(fig["y_new"])
    base = (
        dmpplus.DMPPlus(30).fit(fig["t"], fig["y"]).rollout()
        if reference == "learned"
        else fig["y"]
    )
    np.testing.assert_allclose(r["y"][: fig["i1"]], base[: fig["i1"]])  # the edit keeps the rest
    np.testing.assert_allclose(r["y"][r["i2_new"]], base[fig["i2"]])
    # a sensible reproduction of a 8 cm outline: sub-millimetre RMS error
    assert r["mse_insert"] < 1e-6 and r["mse_batch"] < 1e-6
    with pytest.raises(ValueError, match="reference"):
        insertion.insert_case(fig["t"], fig["y"], 10, 20, fig["y_new"], 30, 16, reference="x")


def test_insertion_section(demos, tmp_path):
    sec = insertion.insertion_section(list(demos), tmp_path, n_cases=8)
    assert sec.numbers["n_cases"] + sec.numbers["n_failed"] == 8
    assert (tmp_path / "fig6_insert.png").exists()
    assert set(sec.numbers["mse_ratio"]) == {"learned", "demonstration"}
    assert ("**supported**" in sec.verdict) == sec.numbers["supported"]
