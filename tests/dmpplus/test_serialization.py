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
    assert data["format"] == "dmpplus-model" and data["version"] == 1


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
