import json
import os

import numpy as np
import pytest

import dmpplus
from dmpplus import serialization

from .conftest import smooth_curve

T, Y = smooth_curve()


@pytest.mark.parametrize(
    "model",
    [
        dmpplus.DMPPlus(12),
        dmpplus.DMPPlus(8, decay="exponential", p=1.5, q=2.5),
        dmpplus.ClassicDMP(20),
    ],
    ids=["linear", "exponential", "classic"],
)
def test_round_trip_gives_the_same_movement(tmp_path, model):
    model.fit(T, Y)
    path = tmp_path / "m.json"
    model.save(path)
    loaded = dmpplus.load(path)
    assert type(loaded) is type(model)
    assert loaded.get_params() == model.get_params()
    np.testing.assert_array_equal(loaded.rollout(), model.rollout())
    data = json.loads(path.read_text())
    assert data["format"] == "dmpplus-model" and data["version"] == serialization.VERSION == 2


def test_selected_model_keeps_its_mse(tmp_path):
    m = dmpplus.select_n_kernels(T, Y, phi=1e-5)
    m.save(tmp_path / "m.json")
    assert dmpplus.load(tmp_path / "m.json").mse_ == m.mse_


def _saved(tmp_path):
    path = tmp_path / "m.json"
    dmpplus.DMPPlus(6).fit(T, Y).save(path)
    return path, json.loads(path.read_text())


def test_wrong_version_is_refused(tmp_path):
    path, data = _saved(tmp_path)
    data["version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="unsupported version 99"):
        dmpplus.load(path)


def _classic_v1(tmp_path, scaled):
    """A version-1 ClassicDMP file (the fields of before ``amplitude_``) with random weights."""
    model = dmpplus.ClassicDMP(15).fit(T, Y)
    data = serialization.to_dict(model)
    data["version"] = 1
    fitted = data["fitted"]
    del fitted["amplitude_"]
    fitted["amplitude_scaled_"] = scaled
    weights = np.random.default_rng(3).normal(size=model.weights_.shape) * 50
    fitted["weights_"] = weights.tolist()
    path = tmp_path / "v1.json"
    path.write_text(json.dumps(data))
    return path, model, weights


@pytest.mark.parametrize("scaled", [[True, True], [True, False]])
def test_version_1_classic_file_is_migrated_to_the_same_forcing(tmp_path, scaled):
    path, model, weights = _classic_v1(tmp_path, scaled)
    loaded = dmpplus.load(path)
    # version 1's forcing, computed here from its definition: (sum psi w / sum psi) x a
    x = np.linspace(1.0, 0.01, 300)
    psi = np.exp(-model.widths_ * (x[:, None] - model.centers_) ** 2)
    a = np.where(scaled, model.goal_ - model.y0_, 1.0)
    old = (psi @ weights) / psi.sum(axis=1, keepdims=True) * x[:, None] * a
    new = loaded.forcing_term(x, model.y0_, model.goal_)
    np.testing.assert_allclose(new, old, rtol=1e-12, atol=1e-12 * np.abs(old).max())
    assert np.all(loaded.amplitude_ > 0)
    again = tmp_path / "v2.json"
    loaded.save(again)  # written as version 2, read back unchanged
    assert json.loads(again.read_text())["version"] == 2
    np.testing.assert_array_equal(dmpplus.load(again).rollout(), loaded.rollout())


def test_version_1_classic_file_with_a_bad_flag_names_the_field(tmp_path):
    path, _, _ = _classic_v1(tmp_path, [True, "yes"])
    with pytest.raises(ValueError, match=r"v1.json: fitted.amplitude_scaled_ must be a non-empty"):
        dmpplus.load(path)


def test_version_1_position_file_is_read_as_it_is(tmp_path):
    path, data = _saved(tmp_path)
    data["version"] = 1
    path.write_text(json.dumps(data))
    np.testing.assert_array_equal(
        dmpplus.load(path).rollout(), dmpplus.DMPPlus(6).fit(T, Y).rollout()
    )


def test_unknown_version_is_refused_in_one_line_naming_it(tmp_path):
    path, data = _saved(tmp_path)
    data["version"] = 3
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError) as info:
        dmpplus.load(path)
    assert str(info.value) == f"{path}: unsupported version 3; this dmpplus reads versions 1 and 2"


def test_damaged_file_is_refused_with_its_position(tmp_path):
    path, _ = _saved(tmp_path)
    path.write_text(path.read_text()[:200])
    with pytest.raises(ValueError, match=r"damaged model file, not valid JSON \(line \d+"):
        dmpplus.load(path)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("kind"), "unknown model kind"),
        (lambda d: d.update(format="other"), "not a dmpplus model"),
        (lambda d: d["fitted"].pop("weights_"), "missing"),
        (lambda d: d["fitted"].update(weights_=[[1, 2]]), r"weights_ must have shape \(6, 2\)"),
        (lambda d: d["fitted"].update(centers_="abc"), "centers_ must be a list of numbers"),
        (lambda d: d["fitted"].update(dt_="fast"), "dt_ must be a number"),
        (lambda d: d["params"].update(colour="red"), "params: .*colour"),
    ],
)
def test_incomplete_or_inconsistent_files_are_refused(tmp_path, edit, message):
    path, data = _saved(tmp_path)
    edit(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message):
        dmpplus.load(path)


def test_failed_save_leaves_the_good_file_in_place(tmp_path, monkeypatch):
    path, before = _saved(tmp_path)

    def crash(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        dmpplus.DMPPlus(20).fit(T, Y).save(path)
    assert json.loads(path.read_text()) == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]  # no temporary file left


def test_unfitted_model_cannot_be_saved(tmp_path):
    with pytest.raises(ValueError, match="not fitted"):
        serialization.save(dmpplus.DMPPlus(), tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()
